"""Algorithm I (LoS awareness mechanism): the camera-frame tether command C_u = Xi(xi).

Zones (eq:elastic_image) are decided per image axis, with the paper's adaptive l_bar and h_bar
(eq:dim_image) and the paper's slip mended: x runs over the width W, y over the height V. With d
the offset of the tag centre from the image centre along one axis of extent N (W or V):
    safe    |d| < l_bar / 2
    elastic |d| < N / 2 - h_bar       (and not safe)
    danger  otherwise
which are the paper's intervals ((N - l)/2, (N + l)/2) and (h, N - h). The tag centre's 2-D zone
of the paper is the worse of the two axis zones.

The error is normalised once, here: e = (c_tag - c_image) / (N / 2) per axis, so e is in [-1, 1]
inside the image and the paper's gains are dimensionless (docs/tether_law.md).
"""
import math
from dataclasses import dataclass
from typing import Sequence, Tuple

from caves_common.config import TetherGains
from caves_common.tether_state import Zone
from caves_control.tag_geometry import TagGeometry


@dataclass(frozen=True)
class CameraCommand:
    zone_x: Zone
    zone_y: Zone
    error: Tuple[float, float]        # normalised (c_tag - c_image)
    error_rate: Tuple[float, float]   # 1/s
    yaw_error: float                  # psi_C, rad
    command: Tuple[float, float, float]  # C_u = [u_x, u_y, u_psi]

    @property
    def zone(self) -> Zone:
        return max(self.zone_x, self.zone_y)


def image_centre(width: int, height: int) -> Tuple[float, float]:
    """c_image in pixel-centre coordinates (origin at the centre of the top-left pixel)."""
    return ((width - 1) / 2.0, (height - 1) / 2.0)


def normalised_error(centre: Tuple[float, float], width: int, height: int) -> Tuple[float, float]:
    cx, cy = image_centre(width, height)
    return ((centre[0] - cx) / (width / 2.0), (centre[1] - cy) / (height / 2.0))


def los_zone(offset_px: float, extent_px: float, side_px: float, diagonal_px: float) -> Zone:
    """Zone of one image axis (eq:elastic_image); offset from the image centre along that axis."""
    distance = abs(offset_px)
    if distance < side_px / 2.0:
        return Zone.SAFE
    if distance < extent_px / 2.0 - diagonal_px:
        return Zone.ELASTIC
    return Zone.DANGER


def _clip(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


def _axis_command(zone: Zone, error: float, rate: float, limit: float, g: TetherGains) -> float:
    if zone == Zone.SAFE:                     # Algorithm I, line 4
        u = g.k_safe_p * error
    elif zone == Zone.ELASTIC:                # line 6
        u = g.k_elastic_p * error + g.k_elastic_d * rate
    else:                                     # line 8: taut tether, full speed with e's sign
        u = math.copysign(limit, error) if error != 0.0 else 0.0
    return _clip(u, limit)


class TetherLaw:
    """Xi of eq:Xi before T_CB: maps what the camera sees to the camera-frame command."""

    def __init__(self, gains: TetherGains, width: int, height: int) -> None:
        if not gains.k_safe_p < gains.k_elastic_p:
            raise ValueError("Algorithm I needs K_s|p < K_e|p")
        self.gains = gains
        self.width = width
        self.height = height

    def error(self, geometry: TagGeometry) -> Tuple[float, float]:
        return normalised_error(geometry.centre, self.width, self.height)

    def zones(self, geometry: TagGeometry) -> Tuple[Zone, Zone]:
        cx, cy = image_centre(self.width, self.height)
        return (los_zone(geometry.centre[0] - cx, self.width, geometry.side_px,
                         geometry.diagonal_px),
                los_zone(geometry.centre[1] - cy, self.height, geometry.side_px,
                         geometry.diagonal_px))

    def axis_command(self, zone: Zone, error: float, rate: float, limit: float) -> float:
        return _axis_command(zone, error, rate, limit, self.gains)

    def command(self, geometry: TagGeometry, error_rate: Sequence[float]) -> CameraCommand:
        g = self.gains
        zone_x, zone_y = self.zones(geometry)
        ex, ey = self.error(geometry)
        ux = self.axis_command(zone_x, ex, error_rate[0], g.u_max_x)
        uy = self.axis_command(zone_y, ey, error_rate[1], g.u_max_y)
        upsi = _clip(g.k_yaw * geometry.yaw_rad, g.u_max_yaw)   # line 11
        return CameraCommand(zone_x, zone_y, (ex, ey), (error_rate[0], error_rate[1]),
                             geometry.yaw_rad, (ux, uy, upsi))


class IbvsLaw(TetherLaw):
    """The baseline's follower (Yao et al. 2023, one-way IBVS): a proportional servo on the same
    normalised error, K_e|p e, with the same limits and no zones (they are still reported)."""

    def axis_command(self, zone: Zone, error: float, rate: float, limit: float) -> float:
        return _clip(self.gains.k_elastic_p * error, limit)
