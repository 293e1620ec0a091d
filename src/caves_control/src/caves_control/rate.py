"""Rates of stamped signals (c_tag_dot of Algorithm I, e_dot of eq:E_design).

The rate is the finite difference between successive samples divided by the difference of their
stamps (image stamps, never wall time), passed through a first-order low-pass filter of time
constant ``filter_tau_s`` (alpha = dt / (tau + dt)). Rules, documented in docs/tether_law.md:
  - the first sample, and the first after a gap longer than ``max_gap_s`` either way (a clock
    that jumped back restarts the rate too), give a rate of 0;
  - a sample whose stamp equals or precedes the last one does not change the rate;
  - components flagged ``angular`` are differenced through wrap_angle, so crossing +-pi is no spike.
"""
from typing import Optional, Sequence, Tuple

from caves_common.angles import wrap_angle


class StampedRate:
    def __init__(self, size: int, filter_tau_s: float, max_gap_s: float,
                 angular: Sequence[bool] = ()) -> None:
        if filter_tau_s < 0.0 or max_gap_s <= 0.0:
            raise ValueError("filter_tau_s must be >= 0 and max_gap_s > 0")
        self._size = size
        self._tau = filter_tau_s
        self._max_gap = max_gap_s
        self._angular = tuple(angular) or (False,) * size
        if len(self._angular) != size:
            raise ValueError("angular flags must match the signal size")
        self._stamp: Optional[float] = None
        self._value: Tuple[float, ...] = ()
        self._rate: Tuple[float, ...] = (0.0,) * size

    @property
    def rate(self) -> Tuple[float, ...]:
        return self._rate

    def reset(self) -> None:
        self._stamp = None
        self._rate = (0.0,) * self._size

    def update(self, stamp: float, value: Sequence[float]) -> Tuple[float, ...]:
        if len(value) != self._size:
            raise ValueError("expected %d values, got %d" % (self._size, len(value)))
        if self._stamp is None or abs(stamp - self._stamp) > self._max_gap:
            self._stamp, self._value, self._rate = stamp, tuple(value), (0.0,) * self._size
            return self._rate
        dt = stamp - self._stamp
        if dt <= 0.0:
            return self._rate
        alpha = dt / (self._tau + dt)
        rate = []
        for i, (new, old) in enumerate(zip(value, self._value)):
            delta = wrap_angle(new - old) if self._angular[i] else new - old
            rate.append(self._rate[i] + alpha * (delta / dt - self._rate[i]))
        self._stamp, self._value, self._rate = stamp, tuple(value), tuple(rate)
        return self._rate
