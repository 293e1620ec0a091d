"""TetherEnd: T_CB, behaviour without a detection, and bad input (counted, never raised)."""
import math

import pytest

from caves_control.tether import Detection, Mode, TetherEnd, body_tether_term, zone_of
from caves_control.tether_law import TetherLaw, Zone
from conftest import square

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
    held = auv_end.update(1.0 + grace / 2, 0.0, W, H, [])
    assert held.mode == Mode.HOLDING and held.body == tracked.body
    assert held.time_since_seen_s == pytest.approx(grace / 2)
    assert zone_of(held)[2] == Zone.LOST
    released = auv_end.update(1.0 + grace + 0.01, 0.0, W, H, [])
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
