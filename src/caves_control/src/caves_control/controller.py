"""The controller F of each robot (eq:F_design): u = sat(sat(E) + T_CB Xi), per axis.

AuvController (U, BlueROV2) and AsvController (S, MallARD) own a TetherEnd and their sub-task.
Inputs arrive with their stamps and the time they were received on the node's clock; inputs older
than ``self_state_timeout_s`` count as missing, and a missing input gives zero on its axes
(docs/tether_law.md, "Safe reactions"). Commands are 6-vectors [x, y, z, roll, pitch, yaw] in the
body frame (REP 103, forward-left-up).
"""
import math
from dataclasses import dataclass, replace
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from caves_common.config import AUV_AXES, AsvConfig, AuvConfig, VetConfig
from caves_common.limits import MAX_ABOVE_SURFACE_M, MAX_DEPTH_M, MAX_POSITION_M
from caves_common.tether_state import Zone
from caves_control.recovery import Recovery
from caves_control.subtask import DepthAttitudeHold, PathFollower, PathTracker, Pose2D
from caves_control.tether import (
    MAX_FUTURE_S,
    Detection,
    Mode,
    TetherEnd,
    TetherOutput,
    age_ok,
    arrival,
)
from caves_control.tether_law import IbvsLaw, TetherLaw

CONTROLLERS = ("vet", "baseline")

Vector6 = Tuple[float, ...]


def saturate(u: Sequence[float], u_max: Dict[str, float]) -> Vector6:
    """Final saturation of F: each axis clipped to its u_max; axes without a limit are zero."""
    out = []
    for axis, value in zip(AUV_AXES, u):   # the body vector's axes, all six
        limit = u_max.get(axis, 0.0)
        out.append(max(-limit, min(limit, value)) if math.isfinite(value) else 0.0)
    return tuple(out)


@dataclass(frozen=True)
class ControlOutput:
    command: Vector6        # cmd_vel, body frame
    subtask: Vector6        # E, saturated to u_max
    tether: TetherOutput    # Xi and its state


@dataclass
class _Stamped:
    stamp: float
    received: float
    value: Tuple[float, ...]


class _RobotController:
    """``baseline``: the paper's comparison (Yao et al. 2023): U servoes on S's tag with IBVS, S
    follows its path and ignores U (its tether state is still computed and reported)."""

    def __init__(self, config: VetConfig, robot: str, parameter_set: str,
                 rotation_body_camera: np.ndarray, baseline: bool = False) -> None:
        self.config = config
        self.robot = config.robot(robot)
        self.gains = config.gains(parameter_set)
        self.baseline = baseline
        law_class = IbvsLaw if baseline else TetherLaw
        law = law_class(config.tether_gains(robot, parameter_set), config.camera.width,
                        config.camera.height)
        # the baseline has no recovery (the paper's comparison); VET's may be disabled in config
        recovery = None if baseline or not config.recovery.enabled else Recovery(
            config.recovery, config.camera, config.tag_size_m, rotation_body_camera,
            (self.robot.u_max["x"], self.robot.u_max["y"]))
        self.tether = TetherEnd(law, rotation_body_camera, config.other(robot).tag_id,
                                config.tether, recovery)
        self._missing: Dict[str, bool] = {}

    def _fresh(self, name: str, sample: Optional[_Stamped], now: float) -> Optional[_Stamped]:
        """The sample if it is recent, by its receipt and by its own stamp (a sample stamped long
        ago is as stale as one received long ago; one from before a clock jump back is not
        recent either: tether.age_ok), else None; each change to missing is counted once."""
        timeout = self.robot.self_state_timeout_s
        fresh = sample is not None and age_ok(now - sample.received, timeout) \
            and age_ok(now - sample.stamp, timeout)
        if not fresh and not self._missing.get(name, False):
            self.tether.reject("missing self-state: no %s for %.2f s"
                               % (name, self.robot.self_state_timeout_s))
        self._missing[name] = not fresh
        return sample if fresh else None

    def _reject_unless_finite(self, name: str, values: Sequence[float]) -> bool:
        if all(math.isfinite(v) for v in values):
            return True
        self.tether.reject("non-finite %s: %r" % (name, tuple(values)))
        return False

    def _arrived(self, name: str, stamp: float, received: float) -> Optional[float]:
        """The arrival time of a self-state sample (tether.arrival), None if its stamp is not
        finite or lies in the future (rejected, counted)."""
        if not self._reject_unless_finite(name, (stamp,)):
            return None
        if stamp > received + MAX_FUTURE_S:
            self.tether.reject("%s stamp in the future: %.6f, the node's clock %.6f"
                               % (name, stamp, received))
            return None
        return arrival(stamp, received)

    def _reject_unless_within(self, name: str, values: Sequence[float], low: float,
                              high: float) -> bool:
        """Finite and within [low, high] (physically possible), else rejected and counted."""
        if not self._reject_unless_finite(name, values):
            return False
        if all(low <= v <= high for v in values):
            return True
        self.tether.reject("%s out of range [%g, %g]: %r" % (name, low, high, tuple(values)))
        return False

    def _subtask(self, tether: TetherOutput, now: float) -> Vector6:
        raise NotImplementedError

    def _tether_term(self, tether: TetherOutput) -> Vector6:
        return tether.body

    def _combine(self, tether: TetherOutput, now: float) -> ControlOutput:
        # E is saturated to u_max before the tether is added: a taut tether (u_max, the danger
        # zone) can then hold a robot's sub-task back, which an unbounded K_p e could not
        # (docs/tether_law.md, "F = E + T_CB Xi").
        e = saturate(self._subtask(tether, now), self.robot.u_max)
        # the sub-task may have rejected inputs too: report them with this output
        tether = replace(tether, rejected_inputs=self.tether.rejected_inputs,
                         last_rejection=self.tether.last_rejection)
        u = tuple(a + b for a, b in zip(e, self._tether_term(tether)))
        return ControlOutput(saturate(u, self.robot.u_max), e, tether)

    def _own_motion(self, stamp: float, now: float) -> None:
        """Tell the recovery where the robot is (in its own world-aligned frame)."""

    def on_detections(self, stamp: float, received: float, width: int, height: int,
                      detections: Sequence[Detection]) -> ControlOutput:
        if self.tether.recovery is not None and math.isfinite(stamp):
            self._own_motion(stamp, received)
        return self._combine(self.tether.update(stamp, received, width, height, detections),
                             received)

    def on_watchdog(self, now: float) -> Optional[ControlOutput]:
        """The safe command while detections are stale; None while they are not."""
        stale = self.tether.stale(now)
        return None if stale is None else self._combine(stale, now)


class AuvController(_RobotController):
    """F^U: E^U (depth, roll, pitch hold) plus U's tether term (x, y, yaw). U has no position:
    for the recovery it dead-reckons its own planar motion from its commands, rotated by its
    IMU yaw (the velocity set-points PX4 tracks)."""

    def __init__(self, config: VetConfig, parameter_set: str, rotation_body_camera: np.ndarray,
                 baseline: bool = False) -> None:
        super().__init__(config, "auv", parameter_set, rotation_body_camera, baseline)
        auv: AuvConfig = config.auv
        self.hold = DepthAttitudeHold(self.gains.auv_kp, self.gains.auv_kd, auv.setpoint,
                                      auv.self_state_rate_filter_tau_s, auv.self_state_timeout_s)
        self._depth: Optional[_Stamped] = None
        self._attitude: Optional[_Stamped] = None
        self._reckoned = (0.0, 0.0)
        self._reckoned_stamp: Optional[float] = None
        self._last_command: Vector6 = (0.0,) * 6

    def _own_motion(self, stamp: float, now: float) -> None:
        attitude = self._fresh("attitude", self._attitude, now)
        yaw = attitude.value[2] if attitude is not None and len(attitude.value) > 2 else None
        if yaw is None or not math.isfinite(yaw):
            return
        last = self._reckoned_stamp
        if last is not None and 0.0 < stamp - last <= self.robot.self_state_timeout_s:
            c, s = math.cos(yaw), math.sin(yaw)
            ux, uy = self._last_command[0], self._last_command[1]
            dt = stamp - last
            self._reckoned = (self._reckoned[0] + (c * ux - s * uy) * dt,
                              self._reckoned[1] + (s * ux + c * uy) * dt)
        self._reckoned_stamp = stamp
        assert self.tether.recovery is not None
        self.tether.recovery.ego(stamp, self._reckoned, yaw)

    def _combine(self, tether: TetherOutput, now: float) -> ControlOutput:
        out = super()._combine(tether, now)
        self._last_command = out.command
        return out

    def on_depth(self, stamp: float, received: float, z: float) -> None:
        at = self._arrived("depth", stamp, received)
        if at is not None and \
                self._reject_unless_within("depth", (z,), -MAX_DEPTH_M, MAX_ABOVE_SURFACE_M):
            self._depth = _Stamped(stamp, at, (z,))

    def on_attitude(self, stamp: float, received: float, roll: float, pitch: float,
                    yaw: float = float("nan")) -> None:
        """yaw (the IMU's heading) is used only by the recovery's dead reckoning."""
        at = self._arrived("attitude", stamp, received)
        if at is not None and \
                self._reject_unless_within("attitude", (roll, pitch), -math.pi, math.pi):
            self._attitude = _Stamped(stamp, at, (roll, pitch, yaw))

    def _subtask(self, tether: TetherOutput, now: float) -> Vector6:
        depth = self._fresh("depth", self._depth, now)
        attitude = self._fresh("attitude", self._attitude, now)
        rp = None if attitude is None else (attitude.stamp,) + attitude.value[:2]
        return self.hold.update(None if depth is None else (depth.stamp,) + depth.value, rp)


class AsvController(_RobotController):
    """F^S: E^S (path follower) plus S's tether term. While S cannot see U (RELEASED or STALE)
    and ``wait_when_lost`` is set, S holds station where it lost U instead of following its path;
    while it recovers (PREDICTING, SEARCHING) the recovery alone moves it in x, y and E^S only
    holds its heading."""

    def __init__(self, config: VetConfig, parameter_set: str, rotation_body_camera: np.ndarray,
                 baseline: bool = False) -> None:
        super().__init__(config, "asv", parameter_set, rotation_body_camera, baseline)
        asv: AsvConfig = config.asv
        self.asv = asv
        self.follower = PathFollower(self.gains.asv_kp, self.gains.asv_kd,
                                     asv.self_state_rate_filter_tau_s, asv.self_state_timeout_s)
        self.tracker = PathTracker(asv.waypoint_radius_m)
        self._pose: Optional[_Stamped] = None
        self._station: Optional[Pose2D] = None
        self.waiting = False

    def on_pose(self, stamp: float, received: float, x: float, y: float, yaw: float) -> None:
        at = self._arrived("pose", stamp, received)
        if at is not None and self._reject_unless_finite("pose", (yaw,)) and \
                self._reject_unless_within("pose", (x, y), -MAX_POSITION_M, MAX_POSITION_M):
            self._pose = _Stamped(stamp, at, (x, y, yaw))

    def _own_motion(self, stamp: float, now: float) -> None:
        pose = self._fresh("pose", self._pose, now)
        if pose is not None:
            assert self.tether.recovery is not None
            self.tether.recovery.ego(pose.stamp, pose.value[:2], pose.value[2])

    def set_area(self, area: Sequence[float]) -> None:
        """The planner's area [x0, x1, y0, y1]: the recovery's search stays inside it."""
        if len(area) == 4 and self.tether.recovery and \
                self._reject_unless_within("area", area, -MAX_POSITION_M, MAX_POSITION_M):
            self.tether.recovery.area = tuple(float(v) for v in area)

    def set_path(self, waypoints: Sequence[Pose2D]) -> None:
        if all(self._reject_unless_finite("waypoint", w[2:]) and
               self._reject_unless_within("waypoint", w[:2], -MAX_POSITION_M, MAX_POSITION_M)
               for w in waypoints):
            self.tracker.set_path(waypoints)

    def _subtask(self, tether: TetherOutput, now: float) -> Vector6:
        pose = self._fresh("pose", self._pose, now)
        if pose is None:
            return (0.0,) * 6
        self.waiting = (not self.baseline and self.asv.wait_when_lost
                        and tether.mode in (Mode.RELEASED, Mode.STALE, Mode.PREDICTING,
                                            Mode.SEARCHING))
        # with recovery on, S also yields to a taut tether: in the danger zone its path is
        # suspended in x, y as while it recovers (docs/tether_law.md, "Recovery")
        recovering = tether.mode in (Mode.PREDICTING, Mode.SEARCHING) or (
            self.tether.recovery is not None and tether.mode == Mode.TRACKING
            and tether.camera is not None and tether.camera.zone >= Zone.ELASTIC)
        target: Optional[Pose2D]
        if self.waiting:
            if self._station is None:
                self._station = pose.value
            target = self._station
        else:
            self._station = None
            target = self.tracker.target(pose.value)
        if target is None:
            return (0.0,) * 6
        e = self.follower.update(pose.stamp, pose.value, target)
        return (0.0, 0.0) + tuple(e[2:]) if recovering else e

    def _tether_term(self, tether: TetherOutput) -> Vector6:
        return (0.0,) * 6 if self.baseline else tether.body


def make_controller(config: VetConfig, robot: str, parameter_set: str,
                    rotation_body_camera: np.ndarray, controller: str = "vet") -> _RobotController:
    if controller not in CONTROLLERS:
        raise ValueError("controller: expected vet or baseline, got %r" % (controller,))
    cls = AuvController if config.robot(robot).name == "auv" else AsvController
    return cls(config, parameter_set, rotation_body_camera, baseline=controller == "baseline")
