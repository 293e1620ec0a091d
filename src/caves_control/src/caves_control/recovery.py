"""Line-of-sight recovery: our addition beyond Algorithm I (docs/tether_law.md, "Recovery").

Once a robot has lost the other's tag for longer than the grace period it does not just let go.
It uses only what it knows alone:
  PREDICTING  where the other robot was (the last image error e, at the distance h = f s / l_bar
              the tag's apparent side gives) and how fast it was leaving the view (e_dot), its
              drift decaying with ``drift_decay_s`` (the vehicles' damping): the predicted
              position P(tau) = P0 + v0 T (1 - exp(-tau / T)) in a world-aligned frame, compared
              with the robot's own motion since (S: its SLAM pose; U: its IMU yaw and its own
              commands integrated, since it has no position). While P lies outside what the
              camera can see it drives there at u_max, like Algorithm I's danger zone; while P
              lies inside the view the loss is an occlusion (a blind camera, not a departure) and
              moving would not help, so it waits.
  SEARCHING   reached P (or twice the time to get there passed) without seeing the tag: a square
              spiral around P with legs of one narrow view half-width at h, so that successive
              passes overlap; S keeps its targets inside its planner's area; U keeps its depth
              (its sub-task E^U is unchanged).
  RELEASED    ``give_up_s`` after the loss: tether term zero, the robot holds station, warned.
Re-acquiring the tag returns to Algorithm I at once, with e_dot restarted (TetherEnd).
"""
import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import numpy as np

from caves_common.config import RecoveryConfig
from caves_common.frames import PinholeCamera

Vec2 = Tuple[float, float]
SEARCH_RINGS = 2        # the spiral's legs grow to this many steps (covers +-(rings + 1) steps)


@dataclass
class Ego:
    """The robot's own planar pose in its own world-aligned frame (S: SLAM; U: dead reckoned)."""
    stamp: float
    xy: Vec2
    yaw: float


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def spiral(step: float, rings: int = SEARCH_RINGS) -> List[Vec2]:
    """Corners of a square spiral around the origin: legs of 1, 1, 2, 2, ... steps turning left."""
    out, x, y = [], 0.0, 0.0
    directions = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))
    for leg in range(2 * rings):
        length = (leg // 2 + 1) * step
        dx, dy = directions[leg % 4]
        x, y = x + dx * length, y + dy * length
        out.append((x, y))
    return out


@dataclass
class _Loss:
    stamp: float            # last sighting
    origin: Vec2            # own position then
    offset: np.ndarray      # P0 - origin, world-aligned (m)
    velocity: np.ndarray    # relative velocity then, world-aligned (m/s)
    half_view: Vec2         # half extents of the view at h along optical x, y (m)
    left_view: bool = False
    phase: int = 0          # 0 predicting, 1 searching, 2 released
    centre: Optional[np.ndarray] = None
    waypoints: List[Vec2] = field(default_factory=list)


class Recovery:
    """One robot's recovery. Feed it ``ego`` (own motion), ``seen`` (each tracked detection),
    then ``command`` for each frame without the tag."""

    PREDICTING, SEARCHING, RELEASED = 0, 1, 2

    def __init__(self, config: RecoveryConfig, camera: PinholeCamera, tag_size_m: float,
                 rotation_body_camera: np.ndarray, u_max: Vec2,
                 area: Optional[Sequence[float]] = None) -> None:
        self.config = config
        self.camera = camera
        self.tag_size_m = tag_size_m
        self.r_bc = np.asarray(rotation_body_camera, dtype=float)[:2, :2]
        self.u_max = np.array(u_max, dtype=float)
        self.area = tuple(area) if area is not None else None   # x0, x1, y0, y1 (S's planner)
        self.ego_state: Optional[Ego] = None
        self._sighting: Optional[_Loss] = None
        self._loss: Optional[_Loss] = None

    def ego(self, stamp: float, xy: Sequence[float], yaw: float) -> None:
        if all(math.isfinite(v) for v in (stamp, xy[0], xy[1], yaw)):
            self.ego_state = Ego(stamp, (float(xy[0]), float(xy[1])), float(yaw))

    def _own(self) -> Ego:
        return self.ego_state or Ego(0.0, (0.0, 0.0), 0.0)

    def seen(self, stamp: float, error: Vec2, error_rate: Sequence[float], side_px: float) -> None:
        """A tracked detection: where the other robot is, and how it moves, in metres."""
        self._loss = None
        if not side_px > 0.0:
            return
        c = self.camera
        h = c.fx * self.tag_size_m / side_px                       # pinhole: l_bar = f s / h
        scale = np.array([c.width / 2.0 / c.fx, c.height / 2.0 / c.fy]) * h
        own = self._own()
        to_world = _rot(own.yaw) @ self.r_bc
        offset = to_world @ (np.array(error) * scale)
        velocity = to_world @ (np.array(error_rate) * scale)
        if np.all(np.isfinite(offset)) and np.all(np.isfinite(velocity)):
            self._sighting = _Loss(stamp, own.xy, offset, velocity, (scale[0], scale[1]))

    def reset(self) -> None:
        self._sighting = self._loss = None

    def predicted(self, stamp: float) -> Optional[np.ndarray]:
        """P(tau) in the world-aligned frame, or None if the other robot was never seen."""
        loss = self._loss or self._sighting
        return None if loss is None else self._predicted(loss, stamp)

    def _predicted(self, loss: _Loss, stamp: float) -> np.ndarray:
        t = self.config.drift_decay_s
        tau = max(0.0, stamp - loss.stamp)
        return np.array(loss.origin) + loss.offset + loss.velocity * t * (1.0 - math.exp(-tau / t))

    def _in_view(self, relative_world: np.ndarray, loss: _Loss) -> bool:
        own = self._own()
        optical = self.r_bc.T @ (_rot(own.yaw).T @ relative_world)
        margin = self.tag_size_m / 2.0
        return bool(abs(optical[0]) < loss.half_view[0] - margin
                    and abs(optical[1]) < loss.half_view[1] - margin)

    def _toward(self, target: np.ndarray, gain: float) -> Tuple[float, float]:
        own = self._own()
        body = _rot(own.yaw).T @ (target - np.array(own.xy))
        u = np.clip(gain * body, -self.u_max, self.u_max)
        return (float(u[0]), float(u[1]))

    def _clamped(self, point: np.ndarray) -> np.ndarray:
        if self.area is None:
            return point
        x0, x1, y0, y1 = self.area
        return np.array([min(max(point[0], x0), x1), min(max(point[1], y0), y1)])

    def command(self, stamp: float) -> Tuple[int, Tuple[float, float]]:
        """(phase, body-frame (u_x, u_y)) for a frame without the tag."""
        if self._loss is None:
            if self._sighting is None:
                return self.RELEASED, (0.0, 0.0)
            self._loss = self._sighting
        loss = self._loss
        tau = stamp - loss.stamp
        if not self.config.enabled or tau >= self.config.give_up_s or loss.phase == self.RELEASED:
            loss.phase = self.RELEASED
            return self.RELEASED, (0.0, 0.0)
        step = min(loss.half_view)
        gain = 2.0 * float(np.max(self.u_max)) / step   # full speed until half a step away
        if loss.phase == self.PREDICTING:
            target = self._clamped(self._predicted(loss, stamp))
            relative = target - np.array(self._own().xy)
            outside = not self._in_view(relative, loss)
            loss.left_view |= outside
            t = self.config.drift_decay_s
            reach = float(np.linalg.norm(loss.offset + loss.velocity * t)) \
                / float(np.max(self.u_max))
            if outside and tau < 2.0 * (t + reach):
                return self.PREDICTING, self._toward(target, gain)
            if not loss.left_view:
                return self.PREDICTING, (0.0, 0.0)   # an occlusion: it is where we look
            loss.phase, loss.centre = self.SEARCHING, target
            loss.waypoints = [tuple(self._clamped(target + np.array(p))) for p in spiral(step)]
        while loss.waypoints and float(np.linalg.norm(
                np.array(loss.waypoints[0]) - np.array(self._own().xy))) < step / 2.0:
            loss.waypoints.pop(0)
        if not loss.waypoints:
            loss.phase = self.RELEASED
            return self.RELEASED, (0.0, 0.0)
        return self.SEARCHING, self._toward(np.array(loss.waypoints[0]), gain)
