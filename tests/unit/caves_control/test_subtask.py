"""E^U and E^S (eq:E_design, eq:E_e, eq:error=0) and S's path tracker."""
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from caves_control.subtask import DepthAttitudeHold, PathFollower, PathTracker


def test_depth_hold_signs_and_zero_xy_yaw():
    hold = DepthAttitudeHold(0.5, 0.15, (-1.0, 0.0, 0.0), 0.0, 1.0)
    u = hold.update((0.0, -0.5), (0.0, 0.1, -0.2))   # too shallow, rolled right, pitched
    assert u[0] == u[1] == u[5] == 0.0               # eq:error=0: x, y, yaw gains are zero
    assert u[2] == pytest.approx(0.5 * (-1.0 + 0.5))  # dive
    assert u[3] == pytest.approx(-0.05) and u[4] == pytest.approx(0.1)


def test_depth_hold_damps_the_measured_rate():
    hold = DepthAttitudeHold(0.5, 0.15, (-1.0, 0.0, 0.0), 0.0, 1.0)
    hold.update((0.0, -1.0), None)
    u = hold.update((0.1, -1.01), None)              # sinking at 0.1 m/s at the set-point
    assert u[2] == pytest.approx(0.5 * 0.01 + 0.15 * 0.1)


def test_depth_hold_without_inputs_is_zero():
    hold = DepthAttitudeHold(0.5, 0.15, (-1.0, 0.0, 0.0), 0.0, 1.0)
    assert hold.update(None, None) == (0.0,) * 6


@given(st.floats(-math.pi, math.pi))
def test_attitude_error_is_wrapped(roll):
    hold = DepthAttitudeHold(1.0, 0.0, (-1.0, math.pi - 0.1, 0.0), 0.0, 1.0)
    u = hold.update(None, (0.0, roll, 0.0))
    assert abs(u[3]) <= math.pi


def test_path_follower_rotates_the_world_error_into_the_body():
    follower = PathFollower(1.0, 0.0, 0.0, 1.0)
    # S heading +y (psi = pi/2), goal 1 m along world +x: that is to S's right (-y body)
    u = follower.update(0.0, (0.0, 0.0, math.pi / 2), (1.0, 0.0, math.pi / 2))
    assert u[:2] == pytest.approx((0.0, -1.0), abs=1e-12) and u[5] == pytest.approx(0.0)


def test_path_follower_yaw_takes_the_short_way():
    follower = PathFollower(1.0, 0.0, 0.0, 1.0)
    u = follower.update(0.0, (0.0, 0.0, math.pi - 0.1), (0.0, 0.0, -math.pi + 0.1))
    assert u[5] == pytest.approx(0.2)


def test_path_follower_damping_uses_the_measured_velocity():
    follower = PathFollower(0.0, 2.0, 0.0, 1.0)
    follower.update(0.0, (0.0, 0.0, 0.0), (5.0, 0.0, 0.0))
    u = follower.update(0.5, (0.05, 0.0, 0.0), (9.0, 0.0, 0.0))   # new target: no kick
    assert u[0] == pytest.approx(-2.0 * 0.1)


def test_path_tracker_advances_and_holds_the_last_waypoint():
    tracker = PathTracker(0.1)
    assert tracker.target((0.0, 0.0, 0.0)) is None
    tracker.set_path([(1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 1.0)])
    assert tracker.target((0.0, 0.0, 0.0)) == (1.0, 0.0, 0.0)
    assert tracker.target((0.95, 0.0, 0.0)) == (1.0, 1.0, 0.0)
    assert not tracker.finished
    # reaching several at once skips to the first one not reached
    assert tracker.target((1.0, 1.0, 0.0)) == (0.0, 1.0, 1.0)
    assert tracker.target((0.0, 1.02, 0.0)) == (0.0, 1.0, 1.0) and tracker.finished
