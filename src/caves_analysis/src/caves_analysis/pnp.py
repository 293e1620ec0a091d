"""Ground truth for real runs (the paper's PnP equation, sec. "Ground truth"):
    W x^U = W_B T^S  B_C T^S  C_T T^(S->U)
U's pose in the world from S's SLAM pose, S's camera mounting, the camera intrinsics and S's
detections of U's tag (cv2.solvePnP, IPPE for a planar square), composed with the inverse of
U's tag mounting to give U's body origin. Works on any bag with S's pose and detections; on a
simulated bag the result is compared with the simulator's ground truth.
"""
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import cv2
import numpy as np

from caves_analysis.pairing import exact, nearest_sample
from caves_analysis.run_data import RunData
from caves_common.config import VetConfig
from caves_common.frames import Pose, rotation_from_quaternion, tag_corners_in_tag_frame


@dataclass
class Reconstruction:
    t: np.ndarray           # stamps of S's images that saw U's tag
    position: np.ndarray    # (n, 3) U's body origin in the world


def _slam_pose(msg) -> Pose:
    p, q = msg.pose.position, msg.pose.orientation
    return Pose(rotation_from_quaternion(q.x, q.y, q.z, q.w), np.array([p.x, p.y, p.z]))


Stamped = Tuple[np.ndarray, List]   # stamps and messages of one topic


def reconstruct_auv(asv_pose: Stamped, asv_detections: Stamped,
                    config: VetConfig) -> Reconstruction:
    """U's body origin in the world for each of S's images that saw U's tag and has a SLAM pose
    of its instant (the nearest within pairing.tolerance; images in a hole of the pose are
    left out)."""
    cam = config.camera
    k = np.array([[cam.fx, 0.0, cam.cx], [0.0, cam.fy, cam.cy], [0.0, 0.0, 1.0]])
    corners_tag = tag_corners_in_tag_frame(config.tag_size_m)
    tag_to_body = config.auv.tag_mount.inverse()
    pose_t, poses = asv_pose
    times, points = [], []
    if not len(pose_t):
        return Reconstruction(np.zeros(0), np.zeros((0, 3)))
    pose_of = nearest_sample(asv_detections[0], pose_t)
    for stamp, array, i in zip(asv_detections[0], asv_detections[1], pose_of):
        tags = [d for d in array.detections if d.id == config.auv.tag_id]
        if not tags or i < 0:                             # i: the SLAM pose of that instant
            continue
        image = np.array([[p.x, p.y] for p in tags[0].corners], dtype=np.float64)
        ok, rvec, tvec = cv2.solvePnP(corners_tag, image, k, None, flags=cv2.SOLVEPNP_IPPE)
        if not ok:
            continue
        camera_from_tag = Pose(cv2.Rodrigues(rvec)[0], tvec.reshape(3))
        world_from_body = _slam_pose(poses[i]).compose(config.asv.camera_mount) \
            .compose(camera_from_tag).compose(tag_to_body)
        times.append(stamp)
        points.append(world_from_body.translation)
    return Reconstruction(np.array(times), np.array(points).reshape(-1, 3))


def reconstruction_error(run: RunData, rec: Reconstruction) -> Optional[Dict[str, float]]:
    """Against the simulator's ground truth at the same stamps, exactly (None for a real run)."""
    ir, it = exact(rec.t, run.t)
    if not len(ir):
        return None
    truth = run.position["auv"][it]
    horizontal = np.hypot(*(rec.position[ir, :2] - truth[:, :2]).T)
    vertical = np.abs(rec.position[ir, 2] - truth[:, 2])
    return {"samples": int(len(ir)), "horizontal_rms_m": float(np.sqrt(np.mean(horizontal ** 2))),
            "horizontal_max_m": float(np.max(horizontal)),
            "vertical_rms_m": float(np.sqrt(np.mean(vertical ** 2)))}
