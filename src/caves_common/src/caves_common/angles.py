"""Angle helpers: every angle and angular error is kept in [-pi, pi] (no unwinding, eq:E_e)."""
import math


def wrap_angle(angle: float) -> float:
    """Wrap an angle in radians to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
