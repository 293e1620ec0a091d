"""The two synthetic cameras (U's looks up at S's tag, S's looks down at U's), one switch:

geometric  the tag's corners projected with the pinhole model and the configured mountings, with
           Gaussian corner noise; seen only if every corner is `border_px` inside the image, the
           tag faces the camera and its mean side is at least `min_side_px`, and then detected
           with the render mode's measured rate at the optical depth c r of the patch of water
           it is seen through (the render mode's medium for the camera's seed, caves_sim.medium);
render     a mono8 image through the water (caves_sim.render); the detector decides.
Dropouts (scheduled bursts or random per-frame loss) blank the geometric detections and, in
render mode, wash the whole frame out, so that the detector fails for real.
"""
from dataclasses import dataclass
from functools import cached_property
from typing import List, Optional, Sequence, Tuple

import numpy as np

from caves_common.config import ROBOTS, RobotConfig, VetConfig
from caves_common.frames import Pose, project_tag, rotation_from_rpy
from caves_control.tag_geometry import tag_geometry
from caves_sim.medium import draw_fields
from caves_sim.scenario import Dropout
from caves_sim.sim_config import CameraParams
from caves_sim.water import Water


def rate_at(curve: Sequence[Sequence[float]], depth: float) -> float:
    """The detection rate at an optical depth c r, interpolated (flat beyond the table's ends)."""
    xs, ys = zip(*curve)
    return float(np.interp(depth, xs, ys))


def camera_seed(scenario_seed: int, robot: str) -> int:
    """The seed of a robot's camera in a scenario: its medium and, in render mode, its images."""
    return scenario_seed + ROBOTS.index(robot)


def body_pose(eta: Sequence[float]) -> Pose:
    return Pose(rotation_from_rpy(eta[3], eta[4], eta[5]), np.array(eta[:3], dtype=float))


@dataclass(frozen=True)
class View:
    corners: Optional[np.ndarray]   # a, b, c, d in pixels if the tag is in front of the camera
    range_m: float                  # camera to tag centre
    facing: bool                    # the printed face towards the camera
    camera_z: float                 # the camera's height in the world (z up, 0 at the surface)
    axis_z: float                   # world z of the optical axis (> 0: looking up)


class Camera:
    def __init__(self, vet: VetConfig, params: CameraParams, robot: str,
                 dropouts: Sequence[Dropout], water: Optional[Water] = None,
                 seed: Optional[int] = None) -> None:
        """``seed`` (camera_seed): the patchy medium the render mode would draw for it, read by
        the geometric mode's detections; without it, the water's c everywhere."""
        self.vet = vet
        self.water = water
        self.seed = seed
        self.params = params
        self.robot: RobotConfig = vet.robot(robot)
        self.target: RobotConfig = vet.other(robot)
        self.dropouts = [d for d in dropouts if d.camera == robot]

    def view(self, viewer_eta: Sequence[float], target_eta: Sequence[float]) -> View:
        camera = body_pose(viewer_eta).compose(self.robot.camera_mount)
        tag = body_pose(target_eta).compose(self.target.tag_mount)
        offset = tag.translation - camera.translation
        # tag frame z points into the printed face: the camera must look at it from the -z side
        facing = float(np.dot(tag.rotation[:, 2], offset)) > 0.0
        corners = project_tag(self.vet.camera, camera, tag, self.vet.tag_size_m)
        return View(corners, float(np.linalg.norm(offset)), facing, float(camera.translation[2]),
                    float(camera.rotation[2, 2]))

    def dropped(self, time: float, rng: np.random.Generator) -> bool:
        """Scheduled bursts and random loss; the random draw is made every frame (determinism)."""
        draw = rng.random()
        for d in self.dropouts:
            if d.probability > 0.0 and draw < d.probability:
                return True
            if d.duration > 0.0 and d.start <= time < d.start + d.duration:
                return True
        return False

    def visible(self, view: View) -> bool:
        if view.corners is None or not view.facing:
            return False
        b = self.params.border_px
        w, h = self.vet.camera.width, self.vet.camera.height
        corners = [(float(x), float(y)) for x, y in view.corners]
        inside = all(b <= x <= w - 1 - b and b <= y <= h - 1 - b for x, y in corners)
        return inside and tag_geometry(corners).side_px >= self.params.min_side_px

    @cached_property
    def c_map(self) -> Optional[np.ndarray]:
        """The medium's c across the image (medium.draw_fields for the seed), drawn when first
        read: only the geometric mode's detections read it, the render mode's Renderer draws its
        own."""
        if self.water is None or self.seed is None or self.water.patchiness <= 0.0:
            return None
        return draw_fields(self.water, self.seed, self.vet.camera.height, self.vet.camera.width)[1]

    def optical_depth(self, view: View) -> float:
        """c r to the tag, c that of the medium at the tag's centre in the image (the water's c
        without a medium; 0 without water)."""
        if self.water is None:
            return 0.0
        c = self.water.beam_attenuation_per_m
        if self.c_map is not None and view.corners is not None:
            h, w = self.c_map.shape
            x, y = view.corners.mean(axis=0)
            c = float(self.c_map[min(h - 1, max(0, int(round(y)))),
                                 min(w - 1, max(0, int(round(x))))])
        return c * view.range_m

    def detections(self, view: View, dropped: bool, rng: np.random.Generator
                   ) -> List[Tuple[int, List[Tuple[float, float]]]]:
        """Geometric mode: [(tag id, corners a..d)], empty when not seen or dropped. Noise is
        drawn every frame (determinism)."""
        noise = rng.normal(0.0, self.params.corner_noise_px, (4, 2))
        if dropped or view.corners is None or not self.visible(view):
            return []
        if self.water is not None:
            rate = rate_at(self.params.water_detection[self.robot.name], self.optical_depth(view))
            if rate < 1.0 and rng.random() >= rate:   # drawn only in water that hides the tag
                return []
        corners = view.corners + noise
        return [(self.target.tag_id, [(float(x), float(y)) for x, y in corners])]
