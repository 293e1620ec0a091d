import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from caves_common.frames import image_square as square
from caves_control.tag_geometry import tag_geometry


def test_square_gives_eq_dim_image():
    g = tag_geometry(square(100.0, 50.0, 40.0))
    assert g.centre == pytest.approx((100.0, 50.0))
    assert g.side_px == pytest.approx(40.0)
    assert g.diagonal_px == pytest.approx(40.0 * math.sqrt(2.0))
    assert g.yaw_rad == pytest.approx(0.0)
    assert g.area_px2 == pytest.approx(1600.0)


def test_rectangle_means_sides_and_diagonals():
    a, b, c, d = (0.0, 0.0), (60.0, 0.0), (60.0, 20.0), (0.0, 20.0)
    g = tag_geometry([a, b, c, d])
    assert g.side_px == pytest.approx((60 + 20 + 60 + 20) / 4.0)
    assert g.diagonal_px == pytest.approx(math.hypot(60, 20))


@given(st.floats(-3.1, 3.1))
def test_yaw_sign_is_rotation_about_optical_axis(yaw):
    # positive yaw turns image x towards image y (clockwise on the screen, y down)
    g = tag_geometry(square(320.0, 240.0, 50.0, yaw))
    assert math.isclose(g.yaw_rad, yaw, abs_tol=1e-9)
    assert g.area_px2 > 0.0


def test_mirrored_corner_order_has_negative_area():
    a, b, c, d = square(0.0, 0.0, 10.0)
    assert tag_geometry([a, d, c, b]).area_px2 < 0.0


def test_wrong_corner_count_is_an_error():
    with pytest.raises(ValueError):
        tag_geometry([(0.0, 0.0)] * 3)
