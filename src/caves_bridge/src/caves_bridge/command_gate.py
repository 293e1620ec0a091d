"""cmd_vel -> the velocity setpoint PX4 gets: clamped to u_max, zero when stale or malformed.

A command is a REP 103 body twist (vx, vy, vz, roll rate, pitch rate, yaw rate). The setpoint keeps
vx, vy, vz and the yaw rate (the type mask has no roll or pitch rate: PX4 holds those itself); axes
the robot does not have (no u_max, e.g. z of the surface robot) are sent as zero.
"""
import math
from typing import Mapping, Optional, Sequence, Tuple

SETPOINT_AXES = (("x", 0), ("y", 1), ("z", 2), ("yaw", 5))
Setpoint = Tuple[float, float, float, float]   # vx, vy, vz (FLU, m/s), yaw rate (about up, rad/s)
ZERO: Setpoint = (0.0, 0.0, 0.0, 0.0)


class CommandGate:
    def __init__(self, u_max: Mapping[str, float], timeout_s: float) -> None:
        self.u_max = dict(u_max)
        self.timeout_s = timeout_s
        self.clamped = 0      # commands with an axis beyond u_max (or on an axis the robot lacks)
        self.malformed = 0    # commands with a NaN or infinity: replaced by zero velocity
        self._setpoint: Setpoint = ZERO
        self._stamp: Optional[float] = None

    def receive(self, twist: Sequence[float], now: float) -> None:
        if len(twist) != 6 or not all(math.isfinite(v) for v in twist):
            self.malformed += 1
            self._setpoint, self._stamp = ZERO, now
            return
        values, clamped = [], False
        for axis, index in SETPOINT_AXES:
            limit = self.u_max.get(axis, 0.0)
            value = min(max(twist[index], -limit), limit)
            clamped |= value != twist[index]
            values.append(value)
        self.clamped += clamped
        self._setpoint, self._stamp = (values[0], values[1], values[2], values[3]), now

    def age(self, now: float) -> Optional[float]:
        """Seconds since the last command, None before the first."""
        return None if self._stamp is None else now - self._stamp

    def timed_out(self, now: float) -> bool:
        age = self.age(now)
        return age is None or age > self.timeout_s

    def setpoint(self, now: float) -> Setpoint:
        """The setpoint to stream now: zero velocity once no command came for timeout_s."""
        return ZERO if self.timed_out(now) else self._setpoint
