"""F (eq:F_design) for both robots: combination, final saturation, safe reactions."""
import math

import pytest

from caves_common.frames import image_square as square
from caves_control.controller import AsvController, AuvController, saturate
from caves_control.tether import Detection, Mode

W, H = 640, 480


def tag(stamp, ctrl, dx=0.0, dy=0.0, tag_id=None, corners=None):
    tag_id = ctrl.tether.tag_id if tag_id is None else tag_id
    corners = corners if corners is not None else square(319.5 + dx, 239.5 + dy, 40.0)
    return ctrl.on_detections(stamp, stamp, W, H, [Detection(tag_id, corners)])


@pytest.fixture
def auv(config):
    return AuvController(config, "sim", config.auv.camera_mount.rotation)


@pytest.fixture
def asv(config):
    return AsvController(config, "sim", config.asv.camera_mount.rotation)


def test_saturate_clips_each_axis_and_zeroes_unlimited_or_nan():
    u = saturate((0.5, -0.5, 0.01, math.nan, 1.0, -1.0), {"x": 0.1, "y": 0.1, "z": 0.2, "roll": 0.2,
                                                           "yaw": 0.2})
    assert u == (0.1, -0.1, 0.01, 0.0, 0.0, -0.2)


def test_auv_combines_depth_hold_and_tether(auv):
    auv.on_depth(0.9, 1.0, -0.5)
    auv.on_attitude(0.9, 1.0, 0.0, 0.0)
    out = tag(1.0, auv, dx=10.0)
    assert out.command[0] == pytest.approx(0.5 * 10.0 / 320.0)   # tether: +x (S is ahead)
    assert out.command[2] == pytest.approx(-0.2)                  # E^U: dive, saturated at u_max.z
    assert out.command[1] == pytest.approx(0.0, abs=1e-12)


def test_auv_without_self_state_keeps_the_tether_and_counts_it(auv):
    out = tag(1.0, auv, dx=10.0)
    assert out.command[2:5] == (0.0, 0.0, 0.0)
    assert out.tether.rejected_inputs == 2 and "missing self-state" in out.tether.last_rejection
    assert tag(1.1, auv, dx=10.0).tether.rejected_inputs == 2   # counted once per loss


def test_stale_self_state_counts_as_missing(auv, config):
    auv.on_depth(0.0, 0.0, -0.5)
    auv.on_attitude(0.0, 0.0, 0.0, 0.0)
    fresh = tag(0.1, auv)
    late = tag(0.1 + config.auv.self_state_timeout_s + 0.1, auv)
    assert fresh.command[2] != 0.0 and late.command[2] == 0.0


def test_nan_self_state_is_rejected(auv):
    auv.on_depth(0.0, 0.0, math.nan)
    auv.on_attitude(0.0, 0.0, math.inf, 0.0)
    out = tag(0.0, auv)
    assert all(math.isfinite(v) for v in out.command)
    assert "non-finite" in "".join(auv.tether.rejections)


def test_auv_watchdog_gives_the_safe_command(auv, config):
    auv.on_depth(0.0, 0.0, -0.8)
    auv.on_attitude(0.0, 0.0, 0.0, 0.0)
    tag(0.0, auv, dx=200.0)
    assert auv.on_watchdog(0.1) is None
    auv.on_depth(0.6, 0.6, -0.8)
    auv.on_attitude(0.6, 0.6, 0.0, 0.0)
    out = auv.on_watchdog(0.6)
    assert out.tether.mode == Mode.STALE
    assert out.command[0] == out.command[1] == out.command[5] == 0.0
    assert out.command[2] == pytest.approx(0.5 * -0.2)           # depth still held


def test_self_state_from_before_a_clock_jump_back_is_not_used(auv):
    """/clock back 10 s: depth and attitude received at 100 s are not 'fresh' at 90 s (their
    age is negative), so E^U is zero on their axes until new samples come; the watchdog is
    STALE with a zero tether term."""
    auv.on_depth(100.0, 100.0, -0.5)
    auv.on_attitude(100.0, 100.0, 0.0, 0.0)
    tag(100.0, auv, dx=200.0)
    out = auv.on_watchdog(90.0)
    assert out is not None and out.tether.mode == Mode.STALE
    assert out.command == (0.0,) * 6
    auv.on_depth(90.05, 90.05, -0.5)                  # the new timeline's samples are used
    auv.on_attitude(90.05, 90.05, 0.0, 0.0)
    assert tag(90.1, auv).command[2] != 0.0


def test_asv_follows_its_goal_while_it_sees_u(asv):
    asv.on_pose(0.0, 0.0, 0.0, 0.0, 0.0)
    asv.set_path([(0.0, 3.0, 0.0)])
    out = tag(0.0, asv)
    assert out.tether.mode == Mode.TRACKING
    assert out.command[1] == pytest.approx(0.1) and out.command[0] == pytest.approx(0.0, abs=1e-9)


def test_asv_waits_for_u_when_it_loses_it(paper_config):
    """recovery.enabled: false, the paper's Algorithm I (with recovery: test_recovery.py)."""
    asv = AsvController(paper_config, "sim", paper_config.asv.camera_mount.rotation)
    asv.on_pose(0.0, 0.0, 0.0, 0.0, 0.0)
    asv.set_path([(0.0, 3.0, 0.0)])
    tag(0.0, asv)
    asv.on_pose(0.3, 0.3, 0.0, 0.03, 0.0)
    held = asv.on_detections(0.3, 0.3, W, H, [])
    assert held.tether.mode == Mode.HOLDING and not asv.waiting
    asv.on_pose(1.0, 1.0, 0.0, 0.1, 0.0)
    released = asv.on_detections(1.0, 1.0, W, H, [])
    assert released.tether.mode == Mode.RELEASED and asv.waiting
    # holds station where it lost U: no push towards the goal, damping only
    asv.on_pose(1.1, 1.1, 0.0, 0.1, 0.0)
    station = asv.on_detections(1.1, 1.1, W, H, [])
    assert abs(station.command[1]) < 0.01
    back = tag(1.2, asv)
    assert back.tether.mode == Mode.TRACKING and not asv.waiting and back.command[1] > 0.05


def test_asv_tether_pulls_towards_u(asv):
    asv.on_pose(0.0, 0.0, 0.0, 0.0, 0.0)
    out = tag(0.0, asv, dx=0.0, dy=-30.0)   # U's tag above the image centre: U is to the left
    assert out.command[1] > 0.0


def test_asv_nan_pose_and_waypoints_are_rejected(asv):
    asv.on_pose(0.0, 0.0, math.nan, 0.0, 0.0)
    asv.set_path([(math.nan, 0.0, 0.0)])
    out = tag(0.0, asv)
    assert all(math.isfinite(v) for v in out.command)
    assert out.tether.rejected_inputs >= 2


def test_impossible_finite_self_state_is_rejected_and_the_last_good_sample_kept(auv):
    auv.on_depth(0.0, 0.0, -0.9)
    auv.on_attitude(0.0, 0.0, 0.0, 0.0)
    held = tag(0.05, auv)
    auv.on_depth(0.1, 0.1, -1e308)                 # one broken reading
    auv.on_attitude(0.1, 0.1, 1e300, 0.0)
    out = tag(0.15, auv)
    assert out.command[2] == pytest.approx(held.command[2])   # depth hold goes on, not 0
    assert out.tether.rejected_inputs == 2 and "out of range" in out.tether.last_rejection


def test_impossible_waypoints_and_poses_are_rejected(asv):
    asv.on_pose(0.0, 0.0, 0.0, 0.0, 0.0)
    asv.set_path([(0.0, 3.0, 0.0)])
    asv.set_path([(1e308, -1e308, 0.0)])
    out = tag(0.0, asv)
    assert out.tether.rejected_inputs == 1 and "waypoint out of range" in out.tether.last_rejection
    assert out.command[1] == pytest.approx(0.1)    # still heading for the good waypoint
    asv.on_pose(0.1, 0.1, 5e300, 0.0, 0.0)
    assert "pose out of range" in tag(0.1, asv).tether.last_rejection


def test_self_state_stamped_long_ago_is_stale_even_if_just_received(auv):
    auv.on_depth(-30.0, 30.0, -0.5)                # stamped 30 s before it arrived
    auv.on_attitude(30.0, 30.0, 0.0, 0.0)
    out = tag(30.0, auv)
    assert out.command[2] == 0.0 and "missing self-state: no depth" in out.tether.last_rejection


def test_a_lagging_node_clock_does_not_make_fresh_input_stale(auv, config):
    """Under simulated time a starved /clock subscriber can leave the node's clock frames behind
    the stamps it receives: samples count from their stamp then, not from the lagging clock (a
    watchdog STALE answer here once let the lockstep run on without the controller)."""
    lag = config.tether.stale_timeout_s + 0.2
    for k in range(40):
        t = 10.0 + k / 30.0
        auv.on_depth(t, t - lag, -0.9)
        auv.on_attitude(t, t - lag, 0.0, 0.0)
        out = auv.on_detections(
            t, t - lag, W, H, [Detection(auv.tether.tag_id, square(319.5, 239.5, 40.0))])
        assert out.tether.mode == Mode.TRACKING and out.command[2] != 0.0
    assert auv.on_watchdog(10.0 + 39 / 30.0) is None
    assert auv.tether.rejected_inputs == 0


def test_self_state_stamped_in_the_future_is_refused(auv):
    auv.on_depth(100.0, 1.0, -0.5)
    assert "depth stamp in the future" in auv.tether.last_rejection
