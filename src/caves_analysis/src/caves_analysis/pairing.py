"""Samples of different topics paired by their stamps, and the holes in a topic.

Never by position in a list: one lost message would shift every later pair.
- Simulation bags: every analysed topic is stamped with its camera frame's instant, so samples
  pair *exactly* (the same stamp, in nanoseconds); an instant one topic lacks is left out.
- Robot bags: two robots' clocks and real drops, so a sample pairs with the other topic's
  *nearest* sample if that is within a tolerance, and is left out otherwise: nothing is
  interpolated or carried across a hole.
- A *gap* is a pair of consecutive stamps further apart than GAP_FACTOR times the topic's nominal
  period (the median interval): one lost frame of a 30 Hz topic is a gap.
- A topic is *out of order* where, in bag order, a stamp repeats one already seen (a duplicated
  message) or lies more than BACK_FACTOR periods before the latest one (a clock or recorder
  fault; a neighbour stamped a fraction of a period earlier, as a watchdog's state may be, is
  not). Pairing by stamp cannot be trusted on such a topic: the analysis refuses it.
"""
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

GAP_FACTOR = 1.5
BACK_FACTOR = 0.5
LISTED_GAPS = 20   # metrics.json lists at most this many gaps of a topic (and counts them all)


def to_ns(t: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


def exact(a: np.ndarray, b: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Indices (ia, ib) of the instants a and b share, to the nanosecond, in time order."""
    _, ia, ib = np.intersect1d(to_ns(a), to_ns(b), assume_unique=False, return_indices=True)
    return ia, ib


def nearest(query: np.ndarray, t: np.ndarray, tolerance_s: float) -> np.ndarray:
    """For each query stamp the index of t's nearest sample (t sorted), -1 where none is within
    tolerance_s."""
    query, t = np.asarray(query, dtype=float), np.asarray(t, dtype=float)
    out = np.full(len(query), -1, dtype=int)
    if not len(t) or not len(query):
        return out
    right = np.clip(np.searchsorted(t, query), 0, len(t) - 1)
    left = np.clip(right - 1, 0, len(t) - 1)
    pick = np.where(np.abs(t[left] - query) <= np.abs(t[right] - query), left, right)
    ok = np.abs(t[pick] - query) <= tolerance_s
    out[ok] = pick[ok]
    return out


def tolerance(t: np.ndarray) -> float:
    """How far a robot-bag sample may be from another topic's sample it pairs with: half the
    gap threshold of that topic, GAP_FACTOR / 2 periods (0 for fewer than two samples). Inside a
    gap only the instants near its edges pair; never its middle."""
    p = period(t)
    return 0.0 if p is None else GAP_FACTOR / 2.0 * p


def nearest_sample(query: np.ndarray, t: np.ndarray) -> np.ndarray:
    """For each query stamp the index (into t, in any order) of t's nearest sample within
    tolerance(t), -1 where there is none: the robot-bag pairing."""
    order = np.argsort(np.asarray(t, dtype=float), kind="stable")
    j = nearest(query, np.asarray(t, dtype=float)[order], tolerance(np.asarray(t)[order]))
    return np.where(j >= 0, order[np.maximum(j, 0)], -1)


def period(t: np.ndarray) -> Optional[float]:
    """The nominal sample interval of a topic: the median of its positive intervals."""
    dt = np.diff(np.asarray(t, dtype=float))
    dt = dt[dt > 0]
    return float(np.median(dt)) if len(dt) else None


@dataclass(frozen=True)
class Gap:
    after_s: float      # the last sample before the hole
    before_s: float     # the first sample after it
    missing: int        # samples the nominal period says are absent

    def as_dict(self) -> Dict:
        return {"after_s": round(self.after_s, 6), "before_s": round(self.before_s, 6),
                "length_s": round(self.before_s - self.after_s, 6), "missing": self.missing}


@dataclass(frozen=True)
class Order:
    """Where a topic's stamps, in bag order, are not a time series."""
    duplicated: int = 0                 # stamps seen before (to the nanosecond)
    backwards: int = 0                  # stamps over BACK_FACTOR periods before the latest
    first_s: Optional[float] = None     # the first such stamp

    @property
    def faults(self) -> int:
        return self.duplicated + self.backwards

    def describe(self) -> str:
        return "%d duplicated and %d going back in time, the first at t = %.3f s" % (
            self.duplicated, self.backwards, self.first_s if self.first_s is not None else 0.0)


def order(t: np.ndarray, nominal_s: Optional[float]) -> Order:
    """The order faults of a stamp series in bag order (see the module's docstring)."""
    ns = to_ns(t[np.isfinite(t)]) if len(t) else np.zeros(0, dtype=np.int64)
    if len(ns) < 2:
        return Order()
    _, first = np.unique(ns, return_index=True)
    repeated = np.ones(len(ns), dtype=bool)
    repeated[first] = False
    latest = np.maximum.accumulate(ns)
    back = np.zeros(len(ns), dtype=bool)
    if nominal_s is not None and nominal_s > 0:
        back[1:] = ns[1:] < latest[:-1] - int(BACK_FACTOR * nominal_s * 1e9)
    repeated &= ~back                   # a stamp far behind the latest went back, even if seen
    faulty = np.nonzero(repeated | back)[0]
    return Order(int(repeated.sum()), int(back.sum()),
                 float(ns[faulty[0]] * 1e-9) if len(faulty) else None)


@dataclass
class Coverage:
    """How complete one topic of a bag is."""
    topic: str
    samples: int
    period_s: Optional[float]
    gaps: List[Gap] = field(default_factory=list)
    order: Order = field(default_factory=Order)

    @property
    def missing(self) -> int:
        return sum(g.missing for g in self.gaps)

    def as_dict(self) -> Dict:
        return {"samples": self.samples, "period_s": self.period_s, "gaps": len(self.gaps),
                "missing_samples": self.missing,
                "gap_list": [g.as_dict() for g in self.gaps[:LISTED_GAPS]],
                "duplicated_stamps": self.order.duplicated,
                "backward_stamps": self.order.backwards}

    def describe(self) -> str:
        if self.order.faults:
            return "%s: %d samples, stamps out of order: %s" % (self.topic, self.samples,
                                                                 self.order.describe())
        if not self.gaps:
            return "%s: %d samples, no gaps" % (self.topic, self.samples)
        longest = max(self.gaps, key=lambda g: g.before_s - g.after_s)
        return ("%s: %d samples, %d gap%s (%d samples missing), first after %.3f s, longest "
                "%.3f s after %.3f s" % (self.topic, self.samples, len(self.gaps),
                                         "" if len(self.gaps) == 1 else "s", self.missing,
                                         self.gaps[0].after_s, longest.before_s - longest.after_s,
                                         longest.after_s))


def gaps(t: np.ndarray, nominal_s: Optional[float], factor: float = GAP_FACTOR) -> List[Gap]:
    """The holes of a sorted stamp series with nominal period nominal_s."""
    t = np.asarray(t, dtype=float)
    if nominal_s is None or nominal_s <= 0 or len(t) < 2:
        return []
    dt = np.diff(t)
    return [Gap(float(t[i]), float(t[i + 1]), int(round(dt[i] / nominal_s)) - 1)
            for i in np.nonzero(dt > factor * nominal_s)[0]]


def coverage(topic: str, t: np.ndarray, nominal_s: Optional[float] = None) -> Coverage:
    """A topic's samples, gaps and order faults (t in bag order); the nominal period is the
    median interval unless given."""
    t = np.asarray(t, dtype=float)
    nominal = nominal_s if nominal_s is not None else period(t)
    return Coverage(topic, int(len(t)), nominal, gaps(t, nominal), order(t, nominal))


def held_intervals(t: np.ndarray, nominal_s: Optional[float], factor: float = GAP_FACTOR
                   ) -> np.ndarray:
    """The intervals t[i] -> t[i+1] during which sample i holds: its own interval, or zero
    across a gap (nothing is known there)."""
    dt = np.diff(np.asarray(t, dtype=float))
    if nominal_s is not None and nominal_s > 0:
        dt = np.where(dt > factor * nominal_s, 0.0, dt)
    return dt


@dataclass(frozen=True)
class FrameCheck:
    """One topic against the frame grid of a simulated run (one message per camera frame)."""
    topic: str
    frames: int
    missing: int
    duplicated: int
    first_gap: Optional[Tuple[float, int]]   # (the first missing frame's instant, its frames)

    @property
    def complete(self) -> bool:
        return self.missing == 0 and self.duplicated == 0

    def describe(self) -> str:
        parts = []
        if self.missing:
            t0, n = self.first_gap  # type: ignore[misc]
            parts.append("%d of %d frames missing, the first gap at t = %.3f s (%d frame%s)"
                         % (self.missing, self.frames, t0, n, "" if n == 1 else "s"))
        if self.duplicated:
            parts.append("%d frames recorded more than once" % self.duplicated)
        return "%s: %s" % (self.topic, "; ".join(parts) or "complete")


def check_frames(topic: str, t: np.ndarray, frames: int, rate_hz: float) -> FrameCheck:
    """Is there exactly one message stamped at each of frames instants k / rate_hz? Messages
    off the grid (e.g. a watchdog's) are not frames and are ignored."""
    k = np.asarray(t, dtype=float) * rate_hz
    index = np.round(k).astype(np.int64)
    on_grid = (np.abs(k - index) < 1e-3) & (index >= 0) & (index < frames)
    counts = np.bincount(index[on_grid], minlength=frames)[:frames]
    absent = np.nonzero(counts == 0)[0]
    first = None
    if len(absent):
        run = 1
        while run < len(absent) and absent[run] == absent[0] + run:
            run += 1
        first = (float(absent[0] / rate_hz), run)
    return FrameCheck(topic, frames, int(len(absent)), int(np.sum(counts > 1)), first)
