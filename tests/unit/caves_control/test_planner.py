import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from caves_control.planner import lawnmower, mission_waypoints, path_length

AREA = [-1.25, 1.91, -0.65, 3.73]


def test_lawnmower_lanes_spacing_and_start_corner():
    points = lawnmower(AREA, 0.8, 0.5, (0.0, 0.0))
    xs = sorted({p[0] for p in points})
    assert xs == pytest.approx([-0.75, 0.05, 0.85])
    assert points[0] == pytest.approx((-0.75, -0.15, 0.0))      # nearest corner first
    assert points[1][1] == pytest.approx(3.23) and points[2][1] == pytest.approx(3.23)
    assert all(p[2] == 0.0 for p in points)
    assert path_length(points, (0.0, 0.0)) == pytest.approx(
        math.hypot(0.75, 0.15) + 3 * 3.38 + 2 * 0.8)


@given(st.floats(0.1, 2.0), st.floats(0.0, 0.6), st.floats(-1.0, 2.0), st.floats(-0.5, 3.5))
def test_lawnmower_stays_inside_and_alternates(spacing, margin, sx, sy):
    points = lawnmower(AREA, spacing, margin, (sx, sy))
    for x, y, _ in points:
        assert AREA[0] + margin - 1e-9 <= x <= AREA[1] - margin + 1e-9
        assert AREA[2] + margin - 1e-9 <= y <= AREA[3] - margin + 1e-9
    for (x0, _, _), (x1, _, _) in zip(points[0::2], points[1::2]):
        assert x0 == x1                       # each lane runs along y
    lanes = [p[0] for p in points[0::2]]
    assert all(abs(abs(b - a) - spacing) < 1e-9 for a, b in zip(lanes, lanes[1:]))


def test_bad_missions_are_refused():
    with pytest.raises(ValueError, match="spacing"):
        lawnmower(AREA, 0.0, 0.1, (0, 0))
    with pytest.raises(ValueError, match="margin"):
        lawnmower(AREA, 0.5, 3.0, (0, 0))
    with pytest.raises(ValueError, match="mission type"):
        mission_waypoints("spiral", [], 0, 0, AREA, (0, 0))
    assert mission_waypoints("goal", [(1.0, 2.0, 0.5)], 0, 0, AREA, (0, 0)) == [(1.0, 2.0, 0.5)]


def test_a_lawnmower_of_too_many_lanes_is_refused():
    """A 1e-9 m spacing asked for a billion lanes (and as many waypoints in memory)."""
    from caves_control.planner import MAX_LANES, lawnmower
    with pytest.raises(ValueError, match="over the limit"):
        lawnmower([0.0, 4.0, 0.0, 3.0], 1e-9, 0.0, (0.0, 0.0))
    assert len(lawnmower([0.0, 4.0, 0.0, 3.0], 4.0 / (MAX_LANES - 2), 0.0, (0.0, 0.0))) \
        == 2 * (MAX_LANES - 1)
