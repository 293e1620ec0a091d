"""Algorithm I: zones, boundaries, signs and saturation (eq:elastic_image, eq:dim_image)."""
import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from caves_common.frames import image_square as square
from caves_control.tag_geometry import tag_geometry
from caves_control.tether_law import (
    TetherGains,
    TetherLaw,
    Zone,
    image_centre,
    los_zone,
    normalised_error,
)

W, H = 640, 480
CX, CY = image_centre(W, H)
GAINS = TetherGains(k_safe_p=0.5, k_elastic_p=1.0, k_elastic_d=0.15, k_yaw=0.5,
                    u_max_x=0.1, u_max_y=0.1, u_max_yaw=0.2)
LAW = TetherLaw(GAINS, W, H)


def command_at(dx, dy, side=40.0, yaw=0.0, rate=(0.0, 0.0), law=LAW):
    return law.command(tag_geometry(square(CX + dx, CY + dy, side, yaw)), rate)


def test_image_centre_is_the_middle_of_the_pixel_grid():
    assert (CX, CY) == (319.5, 239.5)
    assert normalised_error((CX, CY), W, H) == (0.0, 0.0)
    assert normalised_error((CX + 320.0, CY - 240.0), W, H) == (1.0, -1.0)


@pytest.mark.parametrize("offset,zone", [
    (0.0, Zone.SAFE), (19.9, Zone.SAFE), (-19.9, Zone.SAFE),          # |d| < l/2 = 20
    (20.0, Zone.ELASTIC), (-20.0, Zone.ELASTIC),                       # the boundary: elastic
    (320 - 56.6 - 0.1, Zone.ELASTIC),                                  # |d| < W/2 - h
    (320 - 56.5, Zone.DANGER), (-(320 - 56.5), Zone.DANGER), (400.0, Zone.DANGER),
])
def test_x_zone_boundaries_use_the_width(offset, zone):
    assert los_zone(offset, W, 40.0, 56.57) == zone


@pytest.mark.parametrize("offset,zone", [
    (240 - 56.6 - 0.1, Zone.ELASTIC), (240 - 56.5, Zone.DANGER), (-(240 - 56.5), Zone.DANGER),
])
def test_y_zone_boundaries_use_the_height(offset, zone):
    # the paper pairs y with W in Omega_elastic; y runs over the height V (DESIGN.md slips)
    assert los_zone(offset, H, 40.0, 56.57) == zone


def test_safe_zone_is_proportional_with_k_safe():
    c = command_at(10.0, -6.0)
    assert (c.zone_x, c.zone_y, c.zone) == (Zone.SAFE, Zone.SAFE, Zone.SAFE)
    assert c.command[0] == pytest.approx(0.5 * 10.0 / 320.0)
    assert c.command[1] == pytest.approx(0.5 * -6.0 / 240.0)


def test_safe_zone_ignores_the_rate():
    assert command_at(10.0, 0.0, rate=(5.0, 5.0)).command[:2] == command_at(10.0, 0.0).command[:2]


def test_elastic_zone_is_pd_with_k_elastic():
    c = command_at(30.0, 0.0, rate=(-0.1, 0.2))
    assert c.zone_x == Zone.ELASTIC and c.zone_y == Zone.SAFE and c.zone == Zone.ELASTIC
    assert c.command[0] == pytest.approx(1.0 * 30.0 / 320.0 + 0.15 * -0.1)


def test_danger_zone_is_full_speed_with_the_error_sign():
    right, left = command_at(290.0, 0.0), command_at(-290.0, 0.0)
    assert right.zone_x == left.zone_x == Zone.DANGER
    assert right.command[0] == pytest.approx(0.1) and left.command[0] == pytest.approx(-0.1)
    down = command_at(0.0, 200.0)
    assert down.zone_y == Zone.DANGER and down.command[1] == pytest.approx(0.1)
    # axes are independent: a centred y stays calm while x is in danger
    assert right.command[1] == pytest.approx(0.0)


def test_elastic_saturates_at_u_max():
    c = command_at(200.0, 0.0, rate=(10.0, 0.0))
    assert c.zone_x == Zone.ELASTIC and c.command[0] == pytest.approx(0.1)


def test_yaw_is_k_yaw_psi_saturated():
    assert command_at(0.0, 0.0, yaw=0.2).command[2] == pytest.approx(0.5 * 0.2)
    assert command_at(0.0, 0.0, yaw=-3.0).command[2] == pytest.approx(-0.2)


def test_gains_must_order_safe_below_elastic():
    with pytest.raises(ValueError):
        TetherLaw(TetherGains(1.0, 1.0, 0.1, 0.5, 0.1, 0.1, 0.2), W, H)


offsets = st.floats(-300.0, 300.0)
sides = st.floats(8.0, 200.0)


@given(st.floats(8.0, 200.0), st.floats(-0.5, 0.5))
def test_command_vanishes_at_the_desired_state(side, yaw_zero_rate):
    # xi = xi_d: tag centred and aligned (eq:connectivity_2); the rate does not matter in SAFE
    c = command_at(0.0, 0.0, side=side, rate=(yaw_zero_rate, yaw_zero_rate))
    assert c.command == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


@given(offsets, st.floats(-220.0, 220.0), sides, st.floats(-3.1, 3.1),
       st.floats(-100.0, 100.0), st.floats(-100.0, 100.0))
def test_command_is_bounded_and_has_the_error_sign(dx, dy, side, yaw, rx, ry):
    c = command_at(dx, dy, side=side, yaw=yaw, rate=(rx, ry))
    ux, uy, upsi = c.command
    assert abs(ux) <= 0.1 and abs(uy) <= 0.1 and abs(upsi) <= 0.2
    assert all(math.isfinite(v) for v in c.command)
    if c.zone_x != Zone.ELASTIC and abs(dx) > 1e-6:   # without damping, u follows e's sign
        assert ux * dx > 0.0


@given(st.floats(0.0, 150.0), st.floats(10.0, 120.0), st.floats(1.05, 2.0))
def test_zone_follows_the_apparent_tag_size(offset, side, grow):
    # adaptive l_bar, h_bar: the same offset is safer for a bigger (closer) tag, never less safe
    assume(side * grow < 200.0)
    small = command_at(offset, 0.0, side=side).zone_x
    big = command_at(offset, 0.0, side=side * grow).zone_x
    if small == Zone.SAFE:
        assert big == Zone.SAFE
    # safe exactly while the centre is within half the mean side
    assert (small == Zone.SAFE) == (offset < side / 2.0)
