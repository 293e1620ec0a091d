"""The tag as the tether sees it: centre, mean side and mean diagonal (eq:dim_image), in-image yaw.

Corners are in the paper's order a, b, c, d (docs/frames.md): clockwise on the screen, a being the
upper-left corner of an upright tag, in pixels with the origin at the centre of the top-left pixel.
"""
import math
from dataclasses import dataclass
from typing import Sequence, Tuple

Point = Tuple[float, float]


@dataclass(frozen=True)
class TagGeometry:
    centre: Point        # c_tag = mean of a, b, c, d
    side_px: float       # l_bar = (ab + bc + cd + da) / 4
    diagonal_px: float   # h_bar = (ac + bd) / 2
    yaw_rad: float       # psi_C, rotation about the optical axis, 0 when a->b is along image +x
    area_px2: float      # shoelace area of the quadrilateral (positive for a, b, c, d clockwise)


def _distance(p: Point, q: Point) -> float:
    return math.hypot(p[0] - q[0], p[1] - q[1])


def tag_geometry(corners: Sequence[Point]) -> TagGeometry:
    """eq:dim_image for the four corners a, b, c, d."""
    if len(corners) != 4:
        raise ValueError("a tag has 4 corners, got %d" % len(corners))
    a, b, c, d = corners
    centre = ((a[0] + b[0] + c[0] + d[0]) / 4.0, (a[1] + b[1] + c[1] + d[1]) / 4.0)
    side = (_distance(a, b) + _distance(b, c) + _distance(c, d) + _distance(d, a)) / 4.0
    diagonal = (_distance(a, c) + _distance(b, d)) / 2.0
    # psi_C from the two edges that run along the tag's x axis, a->b and d->c.
    ex = (b[0] - a[0]) + (c[0] - d[0])
    ey = (b[1] - a[1]) + (c[1] - d[1])
    yaw = math.atan2(ey, ex)
    # Image y points down, so a clockwise-on-screen polygon has a positive shoelace sum.
    area = 0.5 * sum(p[0] * q[1] - q[0] * p[1] for p, q in ((a, b), (b, c), (c, d), (d, a)))
    return TagGeometry(centre, side, diagonal, yaw, area)
