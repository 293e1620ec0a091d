"""The sub-task controllers E (eq:E_design, eq:E_e) and S's path tracker.

E^U holds U's depth, roll and pitch (its x, y and yaw gains are zero, eq:error=0: U cannot
measure them). E^S is S's PD path follower on x, y, psi, computed in the world frame and rotated
into S's body frame. Both differentiate the measurement, not the error (e_dot = -x_dot for a
set-point that is constant between waypoints), so a new waypoint gives no derivative kick.
Angular errors are wrapped to [-pi, pi].
"""
import math
from typing import List, Optional, Sequence, Tuple, cast

from caves_common.angles import wrap_angle
from caves_control.rate import StampedRate

Pose2D = Tuple[float, ...]   # (x, y, psi): m in the world, rad about world z


class DepthAttitudeHold:
    """E^U: [0, 0, u_z, u_phi, u_theta, 0] = K_p e + K_d e_dot,
    e = [z_d - z, phi_d - phi, theta_d - theta].

    Depth and attitude come from different sensors with their own stamps, so each has its own rate;
    ``None`` for a part whose input is missing or stale gives zero on its axes."""

    def __init__(self, kp: float, kd: float, setpoint: Sequence[float], filter_tau_s: float,
                 max_gap_s: float) -> None:
        self.kp, self.kd = kp, kd
        self.setpoint = tuple(setpoint)
        self._depth_rate = StampedRate(1, filter_tau_s, max_gap_s)
        self._attitude_rate = StampedRate(2, filter_tau_s, max_gap_s, angular=(True, True))

    def update(self, depth: Optional[Tuple[float, ...]],
               attitude: Optional[Tuple[float, ...]]) -> Tuple[float, ...]:
        """depth = (stamp, z); attitude = (stamp, roll, pitch)."""
        u_z = u_roll = u_pitch = 0.0
        if depth is not None:
            (z_rate,) = self._depth_rate.update(depth[0], depth[1:])
            u_z = self.kp * (self.setpoint[0] - depth[1]) - self.kd * z_rate
        else:
            self._depth_rate.reset()
        if attitude is not None:
            roll_rate, pitch_rate = self._attitude_rate.update(attitude[0], attitude[1:])
            u_roll = self.kp * wrap_angle(self.setpoint[1] - attitude[1]) - self.kd * roll_rate
            u_pitch = self.kp * wrap_angle(self.setpoint[2] - attitude[2]) - self.kd * pitch_rate
        else:
            self._attitude_rate.reset()
        return (0.0, 0.0, u_z, u_roll, u_pitch, 0.0)


class PathFollower:
    """E^S: body-frame [u_x, u_y, u_psi] from the world-frame PD on
    [x_d - x, y_d - y, psi_d - psi]."""

    def __init__(self, kp: float, kd: float, filter_tau_s: float, max_gap_s: float) -> None:
        self.kp, self.kd = kp, kd
        self._rate = StampedRate(3, filter_tau_s, max_gap_s, angular=(False, False, True))

    def update(self, stamp: float, pose: Pose2D, target: Pose2D) -> Tuple[float, ...]:
        rate = self._rate.update(stamp, pose)
        error = (target[0] - pose[0], target[1] - pose[1], wrap_angle(target[2] - pose[2]))
        wx, wy, wpsi = (self.kp * e - self.kd * r for e, r in zip(error, rate))
        c, s = math.cos(pose[2]), math.sin(pose[2])   # world -> body: R(psi)^T
        return (c * wx + s * wy, -s * wx + c * wy, 0.0, 0.0, 0.0, wpsi)


class PathTracker:
    """Waypoints for S, taken in order; the next one becomes the target once S is within
    ``radius_m`` of the current one. The last waypoint is held."""

    def __init__(self, radius_m: float) -> None:
        self.radius_m = radius_m
        self._waypoints: List[Pose2D] = []
        self._index = 0
        self._reached = False

    def set_path(self, waypoints: Sequence[Pose2D]) -> None:
        self._waypoints = [cast(Pose2D, tuple(w)) for w in waypoints]
        self._index = 0
        self._reached = False

    @property
    def finished(self) -> bool:
        return bool(self._waypoints) and self._index == len(self._waypoints) - 1 and self._reached

    @property
    def index(self) -> int:
        return self._index

    def target(self, pose: Pose2D) -> Optional[Pose2D]:
        if not self._waypoints:
            return None
        while True:
            w = self._waypoints[self._index]
            self._reached = math.hypot(w[0] - pose[0], w[1] - pose[1]) < self.radius_m
            if not self._reached or self._index == len(self._waypoints) - 1:
                return w
            self._index += 1
