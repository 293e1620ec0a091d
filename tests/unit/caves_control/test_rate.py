import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from caves_common.angles import wrap_angle
from caves_control.rate import StampedRate


def test_first_sample_gives_no_spike():
    r = StampedRate(1, 0.0, 1.0)
    assert r.update(100.0, (5.0,)) == (0.0,)
    assert r.update(100.1, (5.5,)) == pytest.approx((5.0,))


def test_equal_and_backward_stamps_keep_the_rate():
    r = StampedRate(1, 0.0, 1.0)
    r.update(0.0, (0.0,))
    r.update(0.1, (1.0,))
    assert r.update(0.1, (9.0,)) == pytest.approx((10.0,))   # repeated stamp
    assert r.update(0.05, (-9.0,)) == pytest.approx((10.0,))  # out of order
    assert r.update(0.2, (2.0,)) == pytest.approx((10.0,))   # continues from the last good sample


def test_gap_restarts_at_zero():
    r = StampedRate(1, 0.0, 0.5)
    r.update(0.0, (0.0,))
    r.update(0.1, (1.0,))
    assert r.update(0.7, (3.0,)) == (0.0,)


def test_low_pass_filter_alpha():
    r = StampedRate(1, 0.1, 1.0)
    r.update(0.0, (0.0,))
    # raw rate 10, alpha = 0.1 / (0.1 + 0.1) = 0.5
    assert r.update(0.1, (1.0,)) == pytest.approx((5.0,))


def test_angular_components_cross_pi_without_a_spike():
    r = StampedRate(1, 0.0, 1.0, angular=(True,))
    r.update(0.0, (math.pi - 0.01,))
    assert r.update(0.1, (-math.pi + 0.01,)) == pytest.approx((0.2,))


@given(st.floats(-50.0, 50.0), st.floats(-1e3, 1e3))
def test_wrap_angle_range_and_equivalence(a, k):
    w = wrap_angle(a)
    assert -math.pi <= w < math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)


def test_bad_construction_is_refused():
    with pytest.raises(ValueError):
        StampedRate(2, -1.0, 1.0)
    with pytest.raises(ValueError):
        StampedRate(2, 0.1, 1.0, angular=(True,))


def test_a_jump_back_beyond_the_gap_restarts_at_zero():
    """A clock that jumped back (a replayed bag): the rate restarts instead of freezing at its
    pre-jump value until the stamps catch up."""
    r = StampedRate(1, 0.0, 0.5)
    r.update(100.0, (0.0,))
    assert r.update(100.1, (1.0,)) == pytest.approx((10.0,))
    assert r.update(90.0, (1.0,)) == (0.0,)
    assert r.update(90.1, (1.5,)) == pytest.approx((5.0,))
