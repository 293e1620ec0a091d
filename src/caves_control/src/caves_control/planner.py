"""S's planner: the waypoints of a mission (a goal, a list of waypoints, a lawnmower coverage).

The lawnmower covers a rectangle with lanes along y, `spacing` apart in x, `margin` inside its
edges, starting at the corner nearest to S and keeping S's heading at 0 (MallARD is
omnidirectional; a constant heading keeps U's tether yaw at rest).
"""
import math
from typing import List, Sequence, Tuple, cast

Waypoint = Tuple[float, float, float]
MAX_LANES = 1000   # a path S can hold (each lane is two waypoints); a 1e-9 m spacing asked 1e9


def lawnmower(area: Sequence[float], spacing: float, margin: float,
              start: Sequence[float]) -> List[Waypoint]:
    """area = [x_min, x_max, y_min, y_max] (m, world)."""
    x0, x1, y0, y1 = area[0] + margin, area[1] - margin, area[2] + margin, area[3] - margin
    if not (spacing > 0.0 and math.isfinite(spacing)):
        raise ValueError("lawnmower spacing must be > 0, got %g" % spacing)
    if x1 < x0 or y1 < y0:
        raise ValueError("lawnmower margin %g leaves nothing of the area %r" % (margin, list(area)))
    span = (x1 - x0) / spacing
    if not span < MAX_LANES:
        raise ValueError("lawnmower spacing %g m gives over %d lanes across %g m: over the limit"
                         % (spacing, MAX_LANES, x1 - x0))
    lanes = int(math.floor(span + 1e-9)) + 1
    xs = [x0 + i * spacing for i in range(lanes)]
    if start[0] > (x0 + x1) / 2.0:
        xs.reverse()
    ys = (y0, y1) if abs(start[1] - y0) <= abs(start[1] - y1) else (y1, y0)
    points: List[Waypoint] = []
    for i, x in enumerate(xs):
        a, b = ys if i % 2 == 0 else ys[::-1]
        points += [(x, a, 0.0), (x, b, 0.0)]
    return points


def path_length(points: Sequence[Waypoint], start: Sequence[float]) -> float:
    total, (px, py) = 0.0, start
    for x, y, _ in points:
        total += math.hypot(x - px, y - py)
        px, py = x, y
    return total


def mission_waypoints(kind: str, points: Sequence[Sequence[float]], spacing: float, margin: float,
                      area: Sequence[float], start: Sequence[float]) -> List[Waypoint]:
    """The waypoints of a mission: goal (one point), waypoints (as given) or lawnmower."""
    if kind in ("goal", "waypoints"):
        if not points:
            raise ValueError("a %s mission needs at least one point" % kind)
        return [cast(Waypoint, tuple(p)) for p in points]
    if kind == "lawnmower":
        return lawnmower(area, spacing, margin, start)
    raise ValueError("mission type: expected goal, waypoints or lawnmower, got %r" % (kind,))
