"""TetherEnd: T_CB, behaviour without a detection, and bad input (counted, never raised)."""
import math

import pytest

from caves_common.frames import image_square as square
from caves_common.tether_state import Zone
from caves_control.tether import Detection, Mode, TetherEnd, body_tether_term, zone_of
from caves_control.tether_law import TetherLaw

W, H = 640, 480


@pytest.fixture
def auv_end(config):
    law = TetherLaw(config.tether_gains("auv", "sim"), W, H)
    return TetherEnd(law, config.auv.camera_mount.rotation, config.asv.tag_id, config.tether)


def seen(end, stamp, dx=10.0, dy=0.0, tag_id=0, side=40.0, corners=None):
    corners = corners if corners is not None else square(319.5 + dx, 239.5 + dy, side)
    return end.update(stamp, stamp, W, H, [Detection(tag_id, corners)])


def test_t_cb_maps_u_camera_axes_to_body(config):
    # U's upward camera: image right = body forward (+x), image down = body left (+y)
    body = body_tether_term(config.auv.camera_mount.rotation, (0.05, 0.02, 0.1))
    assert body == pytest.approx((0.05, 0.02, 0.0, 0.0, 0.0, 0.1))
    # S's downward camera: image right = forward (+x), image down = right (-y), yaw reversed
    body = body_tether_term(config.asv.camera_mount.rotation, (0.05, 0.02, 0.1))
    assert body == pytest.approx((0.05, -0.02, 0.0, 0.0, 0.0, -0.1))


def test_tracking_gives_the_body_command(auv_end):
    out = seen(auv_end, 1.0)
    assert out.mode == Mode.TRACKING and out.line_of_sight
    assert out.body[0] == pytest.approx(0.5 * 10.0 / 320.0)
    assert zone_of(out) == (Zone.SAFE, Zone.SAFE, Zone.SAFE)


def test_lost_tag_is_held_for_the_grace_period_then_released(auv_end, config):
    grace = config.tether.lost_grace_s
    tracked = seen(auv_end, 1.0, dx=100.0)
    held = auv_end.update(1.0 + grace / 2, 1.0 + grace / 2, W, H, [])
    assert held.mode == Mode.HOLDING and held.body == tracked.body
    assert held.time_since_seen_s == pytest.approx(grace / 2)
    assert zone_of(held)[2] == Zone.LOST
    released = auv_end.update(1.0 + grace + 0.01, 1.0 + grace + 0.01, W, H, [])
    assert released.mode == Mode.RELEASED and released.body == (0.0,) * 6
    # when the tag returns, the rate restarts: no derivative spike from the old position
    back = seen(auv_end, 2.0, dx=-100.0)
    assert back.mode == Mode.TRACKING and back.camera.error_rate == (0.0, 0.0)


def test_never_seen_is_released(auv_end):
    assert auv_end.update(0.0, 0.0, W, H, []).mode == Mode.RELEASED


def test_stale_after_the_timeout_only(auv_end, config):
    assert auv_end.stale(0.0).mode == Mode.STALE          # nothing ever received
    seen(auv_end, 5.0)
    assert auv_end.stale(5.0 + config.tether.stale_timeout_s / 2) is None
    out = auv_end.stale(5.0 + config.tether.stale_timeout_s + 0.01)
    assert out.mode == Mode.STALE and out.body == (0.0,) * 6


@pytest.mark.parametrize("label,corners,tag_id,reason", [
    ("nan", [(math.nan, 1.0), (2.0, 2.0), (3.0, 3.0), (1.0, 3.0)], 0, "non-finite corners"),
    ("inf", [(math.inf, 1.0), (2.0, 2.0), (3.0, 3.0), (1.0, 3.0)], 0, "non-finite corners"),
    ("outside", square(700.0, 240.0, 40.0), 0, "corners outside"),
    ("negative", square(5.0, 240.0, 40.0), 0, "corners outside"),
    ("unknown id", square(320.0, 240.0, 40.0), 7, "unknown tag id"),
    ("zero area", [(10.0, 10.0)] * 4, 0, "degenerate tag"),
    ("collinear", [(10.0, 10.0), (20.0, 10.0), (30.0, 10.0), (40.0, 10.0)], 0, "degenerate tag"),
    ("mirrored", list(reversed(square(320.0, 240.0, 40.0))), 0, "degenerate tag"),
])
def test_bad_detections_are_rejected_and_counted(auv_end, label, corners, tag_id, reason):
    out = auv_end.update(1.0, 1.0, W, H, [Detection(tag_id, corners)])
    assert out.mode == Mode.RELEASED and out.body == (0.0,) * 6
    assert out.rejected_inputs == 1 and out.last_rejection.startswith(reason)


def test_good_tag_beside_a_bad_one_is_used(auv_end):
    good = Detection(0, square(330.0, 240.0, 40.0))
    out = auv_end.update(1.0, 1.0, W, H, [Detection(5, square(100.0, 100.0, 30.0)), good])
    assert out.mode == Mode.TRACKING and out.rejected_inputs == 1


def test_stamps_going_backwards_are_rejected_and_the_last_command_kept(auv_end):
    """The node's clock goes on (2.0, 2.03, 2.06) while an array's stamp goes back."""
    first = seen(auv_end, 2.0, dx=50.0)
    back = auv_end.update(1.0, 2.03, W, H, [Detection(0, square(269.5, 239.5, 40.0))])
    assert back.rejected_inputs == 1 and "backwards" in back.last_rejection
    assert back.body == first.body
    again = auv_end.update(2.0, 2.06, W, H, [Detection(0, square(379.5, 239.5, 40.0))])
    # an equal stamp is accepted, the rate unchanged
    assert again.mode == Mode.TRACKING and again.camera.error_rate == first.camera.error_rate


def test_a_clock_jumping_back_resynchronises_at_once(auv_end, config):
    """/clock back 10 s (rosbag play -l, a restarted simulator): the arrays of the new timeline
    are tracked from the first one, and nothing from before the jump is held."""
    full = seen(auv_end, 100.0, dx=300.0)                       # danger zone: full speed
    assert abs(full.body[0]) > 0.05
    after = seen(auv_end, 90.0, dx=0.0)                         # stamp and clock both back
    assert after.mode == Mode.TRACKING and abs(after.body[0]) < 0.01
    assert "clock went backwards" in after.last_rejection
    assert after.camera.error_rate == (0.0, 0.0)                 # no rate across the jump


def test_no_command_is_held_across_a_clock_jump(auv_end):
    seen(auv_end, 100.0, dx=300.0)
    # an empty array after the jump: not HOLDING the pre-jump command for 10 s
    out = auv_end.update(90.03, 90.03, W, H, [])
    assert out.mode == Mode.RELEASED and out.body == (0.0,) * 6
    # an array refused for its stamp after the jump: nothing held either
    seen(auv_end, 100.0, dx=300.0)
    refused = auv_end.update(math.nan, 90.0, W, H, [])
    assert refused.mode == Mode.RELEASED and refused.body == (0.0,) * 6


@pytest.mark.parametrize("jump_s", [-10.0, -1.5, 10.0])
def test_the_watchdog_sees_a_jump_either_way_as_stale(auv_end, config, jump_s):
    seen(auv_end, 100.0)
    out = auv_end.stale(100.0 + jump_s)
    assert out is not None and out.mode == Mode.STALE and out.body == (0.0,) * 6


def test_the_watchdog_allows_arrival_dated_just_ahead_of_the_clock(auv_end):
    """arrival() dates a message by its stamp when that is up to MAX_FUTURE_S ahead."""
    auv_end.update(100.5, 100.0, W, H, [Detection(0, square(329.5, 239.5, 40.0))])
    assert auv_end.stale(100.1) is None


def _two(first, second):
    return [Detection(0, square(*first, 40.0) if len(first) == 2 else square(*first)),
            Detection(0, square(*second, 40.0) if len(second) == 2 else square(*second))]


@pytest.mark.parametrize("order", [0, 1])
def test_duplicates_resolve_to_the_one_nearest_the_tracked_tag_in_any_order(auv_end, order):
    """A reflection or a second tag with the partner's id: the nearest to the tracked tag is
    used, whatever the array's order (it used to be the last one in the array)."""
    seen(auv_end, 1.0, dx=100.0)
    near, far = (429.5, 239.5), (119.5, 239.5)
    pair = _two(near, far) if order == 0 else _two(far, near)
    out = auv_end.update(1.033, 1.033, W, H, pair)
    alone = TetherEnd(auv_end.law, auv_end.rotation_body_camera, auv_end.tag_id, auv_end.timing)
    seen(alone, 1.0, dx=100.0)
    expected = alone.update(1.033, 1.033, W, H, [Detection(0, square(*near, 40.0))])
    assert out.mode == Mode.TRACKING and out.body == expected.body
    assert out.last_rejection.startswith("duplicate detections")


@pytest.mark.parametrize("order", [0, 1])
def test_untracked_duplicates_resolve_to_the_largest(auv_end, order):
    big, small = (419.5, 239.5, 60.0), (219.5, 239.5, 30.0)
    pair = _two(big, small) if order == 0 else _two(small, big)
    out = auv_end.update(1.0, 1.0, W, H, pair)
    assert out.mode == Mode.TRACKING and out.body[0] > 0.0      # the big one, right of centre
    assert out.rejected_inputs == 1


def test_duplicates_the_rule_cannot_separate_are_refused_and_counted(auv_end):
    out = auv_end.update(1.0, 1.0, W, H, _two((219.5, 239.5), (419.5, 239.5)))   # same size
    assert out.mode == Mode.RELEASED and out.body == (0.0,) * 6
    assert out.last_rejection.startswith("ambiguous detections")
    seen(auv_end, 2.0, dx=0.0)                         # tracked at the centre: equidistant
    out = auv_end.update(2.033, 2.033, W, H, _two((219.5, 239.5), (419.5, 239.5)))
    assert out.mode == Mode.HOLDING and out.last_rejection.startswith("ambiguous detections")


def test_non_finite_stamp_is_rejected(auv_end):
    out = auv_end.update(math.nan, 0.0, W, H, [])
    assert out.rejected_inputs == 1 and all(math.isfinite(v) for v in out.body)


def test_wrong_image_size_is_rejected(auv_end):
    out = auv_end.update(1.0, 1.0, 320, 240, [Detection(0, square(160.0, 120.0, 20.0))])
    assert out.mode == Mode.RELEASED and out.last_rejection.startswith("image size")


def test_rate_uses_image_stamps(auv_end):
    seen(auv_end, 10.0, dx=0.0)
    out = seen(auv_end, 10.1, dx=32.0)      # +0.1 normalised in 0.1 s = 1/s raw, filtered
    alpha = 0.1 / (0.1 + 0.1)
    assert out.camera.error_rate[0] == pytest.approx(alpha * 1.0)


def test_a_future_stamped_array_is_refused_and_latches_nothing(auv_end):
    """One array stamped 5 s (or 4e9 s) ahead used to make every later one 'go backwards' and
    keep the held full-speed command until then."""
    for future in (5.0, 4e9):
        end = TetherEnd(auv_end.law, auv_end.rotation_body_camera, auv_end.tag_id, auv_end.timing)
        seen(end, 1.0, dx=300.0)                                   # danger zone: full speed
        bad = end.update(1.0 + future, 1.03, W, H, [Detection(0, square(619.5, 239.5, 40.0))])
        assert "stamp in the future" in bad.last_rejection and bad.rejected_inputs == 1
        after = seen(end, 1.07, dx=0.0)                            # the stream goes on
        assert after.mode == Mode.TRACKING and after.rejected_inputs == 1
        assert abs(after.body[0]) < 0.01                           # tag centred: no pull


def test_a_stream_that_keeps_going_backwards_is_followed_after_the_grace_period(auv_end):
    """A camera restarted with its clock reset: refused for lost_grace_s, then resynchronised."""
    grace = auv_end.timing.lost_grace_s
    seen(auv_end, 100.0, dx=300.0)
    t = 100.0
    outs = []
    for k in range(1, 40):                     # stamps from 5 s on, received on the node's clock
        t = 100.0 + k / 30.0
        outs.append(auv_end.update(5.0 + k / 30.0, t, W, H,
                                   [Detection(0, square(329.5, 239.5, 40.0))]))
    refused = [o for o in outs if o.mode != Mode.TRACKING]
    assert 0 < len(refused) <= int(grace * 30) + 2
    assert all(o.body[0] == 0.0 or o.mode == Mode.HOLDING for o in refused)
    assert outs[-1].mode == Mode.TRACKING and "resynchronised" in outs[-1].last_rejection


@pytest.mark.parametrize("order", [0, 1])
def test_one_tag_reported_twice_is_one_tag(auv_end, order):
    """The same tag twice (two windows, sub-pixel apart): not ambiguous, one tag whose corners
    are the mean of both, whatever the order."""
    a = Detection(0, square(419.5, 239.5, 40.0))
    b = Detection(0, square(420.5, 239.5, 40.0))
    out = auv_end.update(1.0, 1.0, W, H, [a, b] if order == 0 else [b, a])
    alone = TetherEnd(auv_end.law, auv_end.rotation_body_camera, auv_end.tag_id, auv_end.timing)
    expected = alone.update(1.0, 1.0, W, H, [Detection(0, square(420.0, 239.5, 40.0))])
    assert out.mode == Mode.TRACKING and out.body == pytest.approx(expected.body)
    assert out.rejected_inputs == 0
