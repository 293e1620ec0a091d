"""Frames and mountings (docs/frames.md): REP 103 rotations, camera and tag mountings, pinhole.

Body frames are forward-left-up; camera optical frames are x right, y down, z forward; the tag
frame has x along the tag's a->b edge, y along a->d, z into the printed face, so a camera whose
optical frame equals the tag frame, shifted back along -z, sees the tag upright.
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): fixed-axis roll, pitch, yaw as in REP 103 and URDF."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def rotation_from_quaternion(x: float, y: float, z: float, w: float) -> np.ndarray:
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError("quaternion of zero or non-finite norm")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rpy_from_rotation(r: np.ndarray) -> Tuple[float, float, float]:
    """Inverse of rotation_from_rpy (pitch in [-pi/2, pi/2])."""
    pitch = -math.asin(max(-1.0, min(1.0, r[2, 0])))
    return math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])


def quaternion_from_rotation(r: np.ndarray) -> Tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix."""
    w = math.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) / 2.0,
                      r[2, 1] - r[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) / 2.0,
                      r[0, 2] - r[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) / 2.0,
                      r[1, 0] - r[0, 1])
    return x, y, z, w


@dataclass(frozen=True)
class Pose:
    """A rigid transform: a point p of the child frame is rotation @ p + translation in the
    parent."""
    rotation: np.ndarray
    translation: np.ndarray

    @classmethod
    def from_xyz_rpy(cls, xyz: Sequence[float], rpy: Sequence[float]) -> "Pose":
        return cls(rotation_from_rpy(*rpy), np.asarray(xyz, dtype=float))

    def apply(self, points: np.ndarray) -> np.ndarray:
        return points @ self.rotation.T + self.translation

    def compose(self, child: "Pose") -> "Pose":
        return Pose(self.rotation @ child.rotation,
                    self.rotation @ child.translation + self.translation)

    def inverse(self) -> "Pose":
        rt = self.rotation.T
        return Pose(rt, -rt @ self.translation)


@dataclass(frozen=True)
class PinholeCamera:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def project(self, points_camera: np.ndarray) -> Optional[np.ndarray]:
        """Pixels (pixel-centre origin) of points in the optical frame; None if any is behind."""
        z = points_camera[:, 2]
        if np.any(z <= 1e-6):
            return None
        return np.stack([self.fx * points_camera[:, 0] / z + self.cx,
                         self.fy * points_camera[:, 1] / z + self.cy], axis=1)


def tag_corners_in_tag_frame(size_m: float) -> np.ndarray:
    """Corners a, b, c, d of a tag of edge ``size_m`` (the black square) in its own frame."""
    s = size_m / 2.0
    return np.array([[-s, -s, 0.0], [s, -s, 0.0], [s, s, 0.0], [-s, s, 0.0]])


def image_square(cx: float, cy: float, side: float,
                 yaw: float = 0.0) -> List[Tuple[float, float]]:
    """Image corners a, b, c, d of a square tag of edge ``side`` px centred at (cx, cy), turned by
    ``yaw`` about the optical axis (clockwise on the screen for yaw > 0): what tag_geometry reads
    back (the tests' tags, drawn or as detections)."""
    c, s = math.cos(yaw), math.sin(yaw)
    h = side / 2.0
    return [(cx + c * x - s * y, cy + s * x + c * y)
            for x, y in ((-h, -h), (h, -h), (h, h), (-h, h))]


def project_tag(camera: PinholeCamera, world_from_camera: Pose, world_from_tag: Pose,
                size_m: float) -> Optional[np.ndarray]:
    """The tag's corners a, b, c, d in the image, or None if the tag is behind the camera."""
    corners_world = world_from_tag.apply(tag_corners_in_tag_frame(size_m))
    return camera.project(world_from_camera.inverse().apply(corners_world))
