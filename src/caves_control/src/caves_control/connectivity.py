"""Start-up check of the connectivity of VET (eq:image_connectivity, eq:connectivity).

Two parts, both on the configured mountings, camera and gains:
1. eq:image_connectivity, horizontally: the camera-minus-tag offset of U equals minus that of S,
   so that U's camera is under S's tag exactly when S's camera is over U's tag (eq:connectivity_2:
   both tethers relax at the same relative pose). The vertical part cannot hold (U is under S).
2. eq:connectivity_1, numerically: from that relative pose S is displaced horizontally in several
   directions (and turned), both cameras' views are projected with the pinhole model, Algorithm I
   and T_CB are applied, and each robot's world-frame command must point towards the other robot,
   so that the two commands are opposite.
A configuration that fails is refused with a ConnectivityError that says which robot and why.
"""
import math
from typing import List, Optional, Tuple

import numpy as np

from caves_common.config import ConfigError, RobotConfig, VetConfig
from caves_common.frames import Pose, project_tag, rotation_from_rpy
from caves_control.tag_geometry import tag_geometry
from caves_control.tether import body_tether_term
from caves_control.tether_law import TetherLaw

OFFSET_TOLERANCE_M = 0.01
PROBE_OFFSET_M = 0.1
PROBE_YAW_RAD = 0.2


class ConnectivityError(ConfigError):
    pass


def _world_pose(x: float, y: float, z: float, yaw: float) -> Pose:
    return Pose(rotation_from_rpy(0.0, 0.0, yaw), np.array([x, y, z]))


def world_tether_command(config: VetConfig, parameter_set: str, viewer: RobotConfig,
                         viewer_pose: Pose, target: RobotConfig,
                         target_pose: Pose) -> Optional[np.ndarray]:
    """World-frame [v_x, v_y, yaw rate] of the viewer's tether term, None if the tag is unseen."""
    camera = viewer_pose.compose(viewer.camera_mount)
    corners = project_tag(config.camera, camera, target_pose.compose(target.tag_mount),
                          config.tag_size_m)
    if corners is None:
        return None
    w, h = config.camera.width, config.camera.height
    if not np.all((corners >= 0) & (corners <= [w - 1, h - 1])):
        return None
    law = TetherLaw(config.tether_gains(viewer.name, parameter_set), w, h)
    geometry = tag_geometry([tuple(p) for p in corners])
    body = body_tether_term(viewer.camera_mount.rotation, law.command(geometry, (0.0, 0.0)).command)
    linear = viewer_pose.rotation @ np.array(body[:3])
    return np.array([linear[0], linear[1], body[5]])


def aligned_offset(config: VetConfig) -> np.ndarray:
    """Horizontal position of S relative to U at which U's camera is under S's tag."""
    auv, asv = config.auv, config.asv
    return (auv.camera_mount.translation - asv.tag_mount.translation)[:2]


def check_connectivity(config: VetConfig, parameter_set: str) -> None:
    auv, asv = config.auv, config.asv
    offset_u = (auv.camera_mount.translation - auv.tag_mount.translation)[:2]
    offset_s = (asv.camera_mount.translation - asv.tag_mount.translation)[:2]
    if np.linalg.norm(offset_u + offset_s) > OFFSET_TOLERANCE_M:
        raise ConnectivityError(
            "asv.camera_mount: eq:image_connectivity needs S's camera-minus-tag offset to be minus "
            "U's: U has (%.3f, %.3f) m, so S needs (%.3f, %.3f) m but has (%.3f, %.3f) m; the two "
            "tethers would never relax together"
            % (tuple(offset_u) + tuple(-offset_u) + tuple(offset_s)))
    depth = config.auv.setpoint[0]
    base = aligned_offset(config)
    u_pose = _world_pose(0.0, 0.0, depth, 0.0)
    failures: List[str] = []
    probes: List[Tuple[float, float, float]] = [
        (PROBE_OFFSET_M * math.cos(a), PROBE_OFFSET_M * math.sin(a), 0.0)
        for a in np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)]
    probes += [(0.0, 0.0, PROBE_YAW_RAD), (0.0, 0.0, -PROBE_YAW_RAD)]
    for dx, dy, dyaw in probes:
        s_pose = _world_pose(base[0] + dx, base[1] + dy, 0.0, dyaw)
        u_cmd = world_tether_command(config, parameter_set, auv, u_pose, asv, s_pose)
        s_cmd = world_tether_command(config, parameter_set, asv, s_pose, auv, u_pose)
        probe = "S displaced by (%.2f m, %.2f m, %.2f rad) from the aligned pose" % (dx, dy, dyaw)
        for name, cmd, sign in (("auv", u_cmd, 1.0), ("asv", s_cmd, -1.0)):
            if cmd is None:
                failures.append("%s.camera_mount: %s, %s's camera does not see the other tag"
                                % (name, probe, name))
                continue
            towards = sign * np.array([dx, dy, dyaw])
            if np.dot(cmd[:2], towards[:2]) <= 0.0 and (dx or dy):
                failures.append("%s.camera_mount: %s, %s's tether command (%.3f, %.3f) m/s points "
                                "away from the other robot" % (name, probe, name, cmd[0], cmd[1]))
            if dyaw and cmd[2] * towards[2] <= 0.0:
                failures.append("%s.tag_mount or %s.camera_mount: %s, %s's yaw command %.3f rad/s "
                                "turns away from the other robot's heading"
                                % (name, name, probe, name, cmd[2]))
    if failures:
        raise ConnectivityError("mountings violate eq:connectivity_1 (the two tether commands must "
                                "be opposite):\n  " + "\n  ".join(failures))
