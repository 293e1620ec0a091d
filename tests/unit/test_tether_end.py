"""TetherEnd: T_CB, behaviour without a detection, and bad input (counted, never raised)."""
import math

import pytest

from caves_common.frames import image_square as square
from caves_control.tether import Detection, Mode, TetherEnd, body_tether_term, zone_of
from caves_control.tether_law import TetherLaw, Zone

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
    first = seen(auv_end, 2.0, dx=50.0)
    back = seen(auv_end, 1.0, dx=-50.0)
    assert back.rejected_inputs == 1 and "backwards" in back.last_rejection
    assert back.body == first.body
    again = seen(auv_end, 2.0, dx=60.0)     # an equal stamp is accepted, the rate unchanged
    assert again.mode == Mode.TRACKING and again.camera.error_rate == first.camera.error_rate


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
