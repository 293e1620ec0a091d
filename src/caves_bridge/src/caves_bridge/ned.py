"""REP 103 <-> PX4: world ENU <-> local NED, body FLU <-> FRD. The one place CAVES converts.

Both maps are their own inverses, so each function serves both directions.
"""
import math
from typing import Tuple

from caves_common.angles import wrap_angle

Vec3 = Tuple[float, float, float]


def flu_frd(x: float, y: float, z: float) -> Vec3:
    """Body vector FLU <-> FRD: forward stays, left <-> right and up <-> down flip sign."""
    return (x, -y, -z)


def enu_ned(x: float, y: float, z: float) -> Vec3:
    """World vector ENU <-> NED: east and north swap, up <-> down."""
    return (y, x, -z)


def attitude_enu_ned(roll: float, pitch: float, yaw: float) -> Vec3:
    """Euler angles of R = Rz(yaw) Ry(pitch) Rx(roll): body FLU in ENU <-> body FRD in NED.
    R_NED_FRD = P R_ENU_FLU F with P = enu_ned and F = flu_frd
    (tests/unit/caves_bridge/test_bridge_logic.py)."""
    return (roll, -pitch, wrap_angle(math.pi / 2.0 - yaw))


def body_rates_flu_frd(p: float, q: float, r: float) -> Vec3:
    """Body angular rates FLU <-> FRD (an axial vector transforms like the axes)."""
    return flu_frd(p, q, r)
