"""Physically possible values, one home for both robots' inputs (docs/tether_law.md, "Safe
reactions"; docs/security.md): a finite value beyond these (a 1e308 from a broken driver, a
forged MAVLink field) is refused where it enters, like a NaN.
"""
import math

MAX_DEPTH_M = 300.0        # deeper than any BlueROV2 goes (rated 100 m, 300 m upgraded)
MAX_ABOVE_SURFACE_M = 1.0  # a depth sensor reads at most this far above the water
MAX_POSITION_M = 1000.0    # |x|, |y| of a pose or waypoint in the SLAM map: far beyond any pond
# Absolute pressure a robot's sensor can read: above the air at 9 km (300 hPa: no pond is that
# high) and below 300 m of sea water under the highest surface pressure on record (1084 hPa +
# 1025 kg/m^3 * 9.80665 m/s^2 * 300 m = 31,240 hPa; the Bar30 is rated to 30 bar).
MIN_PRESSURE_HPA = 300.0
MAX_PRESSURE_HPA = 31300.0
# Attitude from an autopilot: angles in radians within +-pi (a little float slack), body rates
# within +-35 rad/s (2000 deg/s, the full scale of the gyros autopilots use).
MAX_ANGLE_RAD = math.pi + 1e-3
MAX_BODY_RATE_RAD_S = 35.0


def within(value: float, low: float, high: float) -> bool:
    """Finite and in [low, high]."""
    return math.isfinite(value) and low <= value <= high
