"""Line-of-sight recovery (caves_control.recovery), phase by phase with synthetic detections, and
its properties: bounded, finite commands and phases that only move forward during one loss."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from caves_common.frames import image_square as square
from caves_control.controller import AsvController, AuvController
from caves_control.recovery import spiral
from caves_control.tether import Detection, Mode

W, H = 640, 480
SIDE = 533.0 * 0.15 / 0.9      # the tag's side in px 0.9 m away


@pytest.fixture
def asv(config):
    s = AsvController(config, "sim", config.asv.camera_mount.rotation)
    s.set_area([-1.0, 1.0, -1.0, 1.0])
    return s


def see(ctrl, t, x_px, y_px=239.5, pose=None):
    if pose is not None:
        ctrl.on_pose(t, t, *pose)
    return ctrl.on_detections(t, t, W, H, [Detection(ctrl.tether.tag_id, square(x_px, y_px, SIDE))])


def lose(ctrl, t, pose=None):
    if pose is not None:
        ctrl.on_pose(t, t, *pose)
    return ctrl.on_detections(t, t, W, H, [])


def leave_to_the_right(ctrl, pose=(0.0, 0.0, 0.0)):
    """U's tag runs to the right edge of S's image (S's forward, +x) at 300 px/s, then is lost."""
    t = 0.0
    for k in range(30):
        t = k / 30.0
        see(ctrl, t, 300.0 + 10.0 * k, pose=pose)
    return t


def fly(ctrl, t0, seconds, pose):
    """S moving as it commands (no dynamics) without seeing U: the outputs, frame by frame."""
    x, y, yaw = pose
    outs = []
    for k in range(1, int(seconds * 30) + 1):
        t = t0 + k / 30.0
        out = lose(ctrl, t, (x, y, yaw))
        u = out.command
        x += (math.cos(yaw) * u[0] - math.sin(yaw) * u[1]) / 30.0
        y += (math.sin(yaw) * u[0] + math.cos(yaw) * u[1]) / 30.0
        outs.append((t, out, (x, y)))
    return outs


def test_predicting_drives_towards_where_the_other_robot_was_going(asv, config):
    t = leave_to_the_right(asv)
    out = lose(asv, t + 0.6, (0.0, 0.0, 0.0))          # past the grace period
    assert out.tether.mode == Mode.PREDICTING and not out.tether.line_of_sight
    assert out.command[0] == pytest.approx(config.asv.u_max["x"])     # full speed, forward
    assert abs(out.command[1]) < 1e-9


def test_the_prediction_follows_the_robots_own_motion_then_it_searches(asv):
    t = leave_to_the_right(asv)
    outs = fly(asv, t, 20.0, (0.0, 0.0, 0.0))
    modes = [o.tether.mode for _, o, _ in outs]
    first_search = modes.index(Mode.SEARCHING)
    # it drove forward (towards the prediction) before searching, and never backwards
    x_then = outs[first_search][2][0]
    assert x_then > 0.3 and all(o.command[0] >= -1e-9 for _, o, _ in outs[:first_search])
    # it searches once the prediction (kept inside the area, x <= 1) is within its view
    predicted = np.minimum(asv.tether.recovery.predicted(outs[first_search][0]), 1.0)
    assert abs(predicted[0] - x_then) < 0.6 * 0.9                  # the view's half-width at h


def test_the_search_is_a_bounded_spiral_inside_the_planners_area(asv, config):
    t = leave_to_the_right(asv)
    outs = fly(asv, t, config.recovery.give_up_s + 1.0, (0.0, 0.0, 0.0))
    xy = np.array([p for _, _, p in outs])
    assert np.all(xy[:, 0] <= 1.0 + 0.05) and np.all(np.abs(xy[:, 1]) <= 1.0 + 0.05)
    searched = [p for _, o, p in outs if o.tether.mode == Mode.SEARCHING]
    assert len(searched) > 30 and np.ptp(np.array(searched)[:, 1]) > 0.2   # it went sideways too
    assert outs[-1][1].tether.mode == Mode.RELEASED and np.abs(outs[-1][1].command[:2]).max() < 0.01


def test_a_tag_lost_in_the_middle_of_the_view_is_an_occlusion_so_the_robot_waits(asv, config):
    for k in range(10):
        see(asv, k / 30.0, 319.5, pose=(0.0, 0.0, 0.0))
    outs = fly(asv, 9 / 30.0, config.recovery.give_up_s + 0.5, (0.0, 0.0, 0.0))
    during = [o for t, o, _ in outs if 1.0 < t < config.recovery.give_up_s]
    assert all(o.tether.mode == Mode.PREDICTING and o.command[:2] == (0.0, 0.0) for o in during)
    assert outs[-1][1].tether.mode == Mode.RELEASED


def test_reacquiring_returns_to_algorithm_i_with_the_rate_restarted(asv):
    t = leave_to_the_right(asv)
    assert lose(asv, t + 1.0, (0.0, 0.0, 0.0)).tether.mode == Mode.PREDICTING
    back = see(asv, t + 1.1, 580.0, pose=(0.1, 0.0, 0.0))
    assert back.tether.mode == Mode.TRACKING and back.tether.camera.error_rate == (0.0, 0.0)
    again = lose(asv, t + 1.2, (0.1, 0.0, 0.0))
    assert again.tether.mode == Mode.HOLDING              # a new loss starts from the grace period


def test_disabled_recovery_is_the_papers_hold_then_release(paper_config):
    s = AsvController(paper_config, "sim", paper_config.asv.camera_mount.rotation)
    t = leave_to_the_right(s)
    assert s.tether.recovery is None
    assert lose(s, t + 0.6, (0.0, 0.0, 0.0)).tether.mode == Mode.RELEASED


def test_the_baseline_has_no_recovery(config):
    assert AsvController(config, "sim", config.asv.camera_mount.rotation,
                         baseline=True).tether.recovery is None


def test_u_dead_reckons_from_its_commands_and_imu_yaw(config):
    u = AuvController(config, "sim", config.auv.camera_mount.rotation)
    for k in range(30):                      # S's tag runs to the right of U's image: U's forward
        t = k / 30.0
        u.on_depth(t, t, -1.0)
        u.on_attitude(t, t, 0.0, 0.0, math.pi / 2)        # U faces +y in its own frame
        u.on_detections(t, t, W, H, [Detection(u.tether.tag_id, square(300.0 + 10.0 * k, 239.5,
                                                                        SIDE))])
    for k in range(1, 60):
        t = 29 / 30.0 + k / 30.0
        u.on_depth(t, t, -1.0)
        u.on_attitude(t, t, 0.0, 0.0, math.pi / 2)
        out = u.on_detections(t, t, W, H, [])
    recovery = u.tether.recovery
    assert out.tether.mode == Mode.PREDICTING and out.command[0] > 0.05   # forward, in the body
    x, y = recovery.ego_state.xy
    assert y > 0.1 and abs(x) < 0.02       # forward is +y in U's world-aligned frame
    assert out.command[2] == pytest.approx(0.0, abs=0.05)   # depth hold is untouched


def test_spiral_legs_grow_and_turn_left():
    pts = spiral(1.0, rings=2)
    assert pts == [(1.0, 0.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)]


events = st.lists(st.tuples(
    st.sampled_from(["seen", "lost", "pose"]),
    st.floats(-100.0, 740.0, allow_nan=False), st.floats(-100.0, 580.0, allow_nan=False),
    st.floats(0.001, 2.0), st.floats(-3.0, 3.0, allow_nan=False)), min_size=1, max_size=80)


@settings(max_examples=150, deadline=None)
@given(events)
def test_commands_are_bounded_finite_and_phases_move_forward(config, script):
    s = AsvController(config, "sim", config.asv.camera_mount.rotation)
    s.set_path([(0.0, 3.0, 0.0)])
    s.set_area([-1.0, 1.0, -1.0, 1.0])
    t, pose = 0.0, (0.0, 0.0, 0.0)
    order = {Mode.TRACKING: 0, Mode.HOLDING: 1, Mode.PREDICTING: 2, Mode.SEARCHING: 3,
             Mode.RELEASED: 4}
    last = None
    for kind, a, b, dt, c in script:
        t += dt
        if kind == "pose":
            pose = (a / 300.0, b / 300.0, c)
            s.on_pose(t, t, *pose)
            continue
        s.on_pose(t, t, *pose)
        if kind == "seen" and 0.0 <= a < W and 0.0 <= b < H:
            out = see(s, t, a, b)
        else:
            out = lose(s, t)
        u = out.command
        assert all(math.isfinite(v) for v in u)
        assert abs(u[0]) <= config.asv.u_max["x"] + 1e-12
        assert abs(u[1]) <= config.asv.u_max["y"] + 1e-12
        mode = out.tether.mode
        if mode == Mode.TRACKING:
            last = None
        elif last is not None and mode in order:
            assert order[mode] >= order[last], (last, mode)
        if mode in order and mode != Mode.TRACKING:
            last = mode
