"""fcu-check's stream rate: counted on the FCU's own clock (time_boot_ms), not on this
process's, which a loaded machine delays."""
import pytest

from caves_bridge.fcu_check import stream_rate_hz

FIFTY_HZ = [1000 + 20 * k for k in range(100)]   # two seconds of a 50 Hz stream


def test_a_stream_read_in_time_has_its_rate():
    assert stream_rate_hz(FIFTY_HZ, 2.0) == pytest.approx(50.0)


def test_a_stream_read_late_keeps_its_rate():
    # a check starved for 0.6 s of its 2 s window reads only the first 70 messages before the
    # window closes: 35 per second of its own clock, still 50 per second of the FCU's
    assert stream_rate_hz(FIFTY_HZ[:70], 2.0) == pytest.approx(50.0)
    assert stream_rate_hz(list(reversed(FIFTY_HZ)), 2.0) == pytest.approx(50.0)


def test_a_slow_stream_is_slow():
    assert stream_rate_hz([1000 + 50 * k for k in range(40)], 2.0) == pytest.approx(20.0)


def test_without_a_usable_clock_the_count_over_the_window():
    assert stream_rate_hz([], 2.0) == 0.0
    assert stream_rate_hz([5000], 2.0) == pytest.approx(0.5)
    assert stream_rate_hz([0] * 60, 2.0) == pytest.approx(30.0)   # an FCU that stamps nothing
