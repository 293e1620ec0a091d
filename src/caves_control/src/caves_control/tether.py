"""One robot's end of the Virtual Elastic Tether: from a detection array to the body-frame term.

TetherEnd checks each detection array, picks the other robot's tag, runs Algorithm I (TetherLaw)
and maps the command to the body frame with T_CB (eq:Xi). What it does without a detection
(docs/tether_law.md, "No detection"):
  TRACKING  the tag is seen: Xi as Algorithm I says;
  HOLDING   the tag was lost less than ``lost_grace_s`` ago: the last command is held;
  RELEASED  lost for longer (or never seen): the tether term is zero and c_tag_dot restarts;
  STALE     no detection message at all for ``stale_timeout_s``: the tether term is zero.
With recovery enabled (caves_control.recovery, our addition) RELEASED comes only after
  PREDICTING  driving to where the other robot is predicted to be, and
  SEARCHING   a bounded search pattern around that prediction.
Bad input never raises: it is rejected, counted by reason, and treated as "no detection".
Time can jump (a replayed bag, a restarted simulator, an NTP step): a node clock that goes
backwards resynchronises at once, and every age is judged in both directions (``age_ok``).
"""
import math
from collections import Counter
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from caves_common.config import TetherTiming
from caves_common.tether_state import Mode, Zone
from caves_control.rate import StampedRate
from caves_control.recovery import Recovery
from caves_control.tag_geometry import Point, TagGeometry, tag_geometry
from caves_control.tether_law import CameraCommand, TetherLaw

# Tolerance for corners on the image border (sub-pixel refinement may land just outside).
BORDER_TOLERANCE_PX = 1.0
# An image stamped this far after the node's clock is refused: camera and node share one clock
# (the robot's), so a later stamp is a broken or hostile publisher, never skew.
MAX_FUTURE_S = 1.0
# Two detections of the partner's id whose distances to the tracked tag (or, untracked, whose
# sides) differ by less than this (px) cannot be told apart: the array is refused as ambiguous.
AMBIGUOUS_PX = 2.0
ZERO6 = (0.0,) * 6


_PHASE_MODE = {Recovery.PREDICTING: Mode.PREDICTING, Recovery.SEARCHING: Mode.SEARCHING,
               Recovery.RELEASED: Mode.RELEASED}


@dataclass(frozen=True)
class Detection:
    tag_id: int
    corners: Sequence[Point]   # a, b, c, d


@dataclass(frozen=True)
class TetherOutput:
    stamp: float
    mode: Mode
    camera: Optional[CameraCommand]   # None while nothing is seen
    body: Tuple[float, ...]           # [x, y, z, roll, pitch, yaw] body-frame tether term
    time_since_seen_s: float
    rejected_inputs: int
    last_rejection: str

    @property
    def line_of_sight(self) -> bool:
        return self.mode == Mode.TRACKING


def body_tether_term(rotation_body_camera: np.ndarray,
                     command: Sequence[float]) -> Tuple[float, ...]:
    """eq:Xi: [u_x, u_y, 0, 0, 0, u_psi] = T_CB C_u, the camera-frame (u_x, u_y) lying in the
    optical x-y plane and u_psi about optical z; z, roll and pitch are left to the sub-task."""
    linear = rotation_body_camera @ np.array([command[0], command[1], 0.0])
    angular = rotation_body_camera @ np.array([0.0, 0.0, command[2]])
    return (float(linear[0]), float(linear[1]), 0.0, 0.0, 0.0, float(angular[2]))


class TetherEnd:
    def __init__(self, law: TetherLaw, rotation_body_camera: np.ndarray, tag_id: int,
                 timing: TetherTiming, recovery: Optional[Recovery] = None) -> None:
        self.law = law
        self.recovery = recovery
        self.rotation_body_camera = np.asarray(rotation_body_camera, dtype=float)
        self.tag_id = tag_id
        self.timing = timing
        self._rate = StampedRate(2, timing.rate_filter_tau_s, timing.rate_max_gap_s)
        self._last_stamp: Optional[float] = None
        self._last_seen: Optional[float] = None
        self._last_received: Optional[float] = None   # receipt time of the last array
        self._clock: Optional[float] = None            # the node's clock at the last array
        self._tracked: Optional[TagGeometry] = None    # the tag of the last TRACKING output
        self._held: Optional[TetherOutput] = None
        self._held_received = -math.inf              # receipt time of the held output
        self._backwards_since: Optional[float] = None  # receipt time stamps began going back
        self.rejections: Counter = Counter()
        self.last_rejection = ""

    @property
    def rejected_inputs(self) -> int:
        return sum(self.rejections.values())

    def reject(self, reason: str) -> None:
        self.rejections[reason.split(":")[0]] += 1
        self.last_rejection = reason

    def _check(self, detection: Detection, width: int, height: int) -> Optional[TagGeometry]:
        if detection.tag_id != self.tag_id:
            self.reject("unknown tag id: %d (expected %d)" % (detection.tag_id, self.tag_id))
            return None
        corners = list(detection.corners)
        if len(corners) != 4 or not all(len(p) == 2 for p in corners):
            self.reject("malformed corners: expected 4 points")
            return None
        if not all(math.isfinite(v) for p in corners for v in p):
            self.reject("non-finite corners: %r" % (corners,))
            return None
        t = BORDER_TOLERANCE_PX
        if not all(-t - 0.5 <= x <= width - 0.5 + t and -t - 0.5 <= y <= height - 0.5 + t
                   for x, y in corners):
            self.reject("corners outside the %dx%d image: %r" % (width, height, corners))
            return None
        geometry = tag_geometry(corners)
        if geometry.area_px2 < self.timing.min_tag_area_px2:
            self.reject("degenerate tag: area %.1f px^2 (corners %r)"
                        % (geometry.area_px2, corners))
            return None
        return geometry

    def _output(self, stamp: float, mode: Mode, camera: Optional[CameraCommand],
                body: Tuple[float, ...]) -> TetherOutput:
        since = 0.0 if mode == Mode.TRACKING else (
            math.inf if self._last_seen is None else max(0.0, stamp - self._last_seen))
        return TetherOutput(stamp, mode, camera, body, since, self.rejected_inputs,
                            self.last_rejection)

    def update(self, stamp: float, received: float, width: int, height: int,
               detections: Sequence[Detection]) -> TetherOutput:
        """One detection array: image ``stamp``, ``received`` on the node's clock."""
        if self._clock is not None and received < self._clock:
            # the node's clock went backwards: nothing measured before the jump can be aged
            self.reject("clock went backwards: %.6f after %.6f, resynchronised"
                        % (received, self._clock))
            self._resynchronise()
        self._clock = received
        self._last_received = arrival(stamp, received)
        if width != self.law.width or height != self.law.height:
            self.reject("image size: %dx%d, configured %dx%d"
                        % (width, height, self.law.width, self.law.height))
            detections = ()
        if not math.isfinite(stamp) or stamp > received + MAX_FUTURE_S:
            self.reject("stamp in the future: %.6f, the node's clock %.6f" % (stamp, received))
            return self._refused(received)
        if self._last_stamp is not None and stamp < self._last_stamp:
            if self._backwards_since is None:
                self._backwards_since = received
            if received - self._backwards_since <= self.timing.lost_grace_s:
                self.reject("stamp went backwards: %.6f after %.6f" % (stamp, self._last_stamp))
                return self._refused(received)
            # still going backwards after the grace period: the clock was reset (a restarted
            # camera, a bag replayed): follow the new timeline from scratch
            self.reject("stamps went backwards for %.2f s: resynchronised at %.6f"
                        % (received - self._backwards_since, stamp))
            self._resynchronise()
        self._backwards_since = None
        self._last_stamp = stamp
        valid = [(d.corners, g) for d in detections
                 for g in (self._check(d, width, height),) if g is not None]
        geometry = self._select(merged(valid))
        if geometry is not None:
            rate = self._rate.update(stamp, self.law.error(geometry))
            camera = self.law.command(geometry, rate)
            if self.recovery is not None:
                self.recovery.seen(stamp, camera.error, rate, geometry.side_px)
            self._last_seen = stamp
            self._held = self._output(stamp, Mode.TRACKING, camera,
                                      body_tether_term(self.rotation_body_camera, camera.command))
            self._held_received = received
            self._tracked = geometry
            return self._held
        return self._lost(stamp)

    def _resynchronise(self) -> None:
        """Follow a new timeline from scratch: no rate, no held command, no sighting."""
        self._rate.reset()
        self._last_seen = None
        self._last_stamp = None
        self._backwards_since = None
        self._held = None
        self._held_received = -math.inf
        self._tracked = None
        if self.recovery is not None:
            self.recovery.reset()

    def _select(self, candidates: Sequence[TagGeometry]) -> Optional[TagGeometry]:
        """The partner's tag among valid detections of its id, by a rule that does not depend on
        the array's order (docs/tether_law.md, "Safe reactions"): one is used as it is; of
        several (a reflection, a second tag), the one nearest the tag tracked in the last output,
        or, with none tracked, the largest (the direct view is nearer the camera than any
        reflection of it). Two that the rule cannot separate make the array ambiguous: refused."""
        if len(candidates) <= 1:
            return candidates[0] if candidates else None
        tracked = self._tracked
        if tracked is not None:
            def key(g: TagGeometry) -> float:
                return math.hypot(g.centre[0] - tracked.centre[0],
                                  g.centre[1] - tracked.centre[1])
        else:
            def key(g: TagGeometry) -> float:
                return -g.side_px
        ranked = sorted(candidates, key=key)
        if key(ranked[1]) - key(ranked[0]) < AMBIGUOUS_PX:
            self.reject("ambiguous detections: %d of tag id %d that the rule cannot tell apart"
                        % (len(candidates), self.tag_id))
            return None
        self.reject("duplicate detections: %d of tag id %d, the %s used" % (
            len(candidates), self.tag_id,
            "largest" if tracked is None else "one nearest the tracked tag"))
        return ranked[0]

    def _refused(self, received: float) -> TetherOutput:
        """The output for a refused array: the held command within the grace period (by the
        node's clock), then nothing: a bad stamp never keeps a command alive."""
        if self._held is not None and \
                age_ok(received - self._held_received, self.timing.lost_grace_s, strict=True):
            return self._output(self._held.stamp, Mode.HOLDING, self._held.camera, self._held.body)
        stamp = self._last_stamp if self._last_stamp is not None else 0.0
        return self._output(stamp, Mode.RELEASED, None, ZERO6)

    def _lost(self, stamp: float) -> TetherOutput:
        if (self._held is not None and self._last_seen is not None
                and age_ok(stamp - self._last_seen, self.timing.lost_grace_s, strict=True)):
            return self._output(stamp, Mode.HOLDING, self._held.camera, self._held.body)
        self._rate.reset()
        self._held = None
        self._tracked = None
        if self.recovery is not None:
            phase, (ux, uy) = self.recovery.command(stamp)
            return self._output(stamp, _PHASE_MODE[phase], None, (ux, uy, 0.0, 0.0, 0.0, 0.0))
        return self._output(stamp, Mode.RELEASED, None, ZERO6)

    def stale(self, now: float) -> Optional[TetherOutput]:
        """The watchdog: a STALE output if no detection array arrived for stale_timeout_s."""
        if self._last_received is not None \
                and age_ok(now - self._last_received, self.timing.stale_timeout_s):
            return None
        self._rate.reset()
        self._held = None
        self._tracked = None
        if self.recovery is not None:
            self.recovery.reset()
        return self._output(now, Mode.STALE, None, ZERO6)


def arrival(stamp: float, received: float) -> float:
    """When a message arrived: its receipt on the node's clock, but never before its own stamp
    (a node whose clock lags, e.g. a starved /clock subscriber under simulated time, would
    otherwise take fresh data for stale). Stamps beyond MAX_FUTURE_S are refused beforehand."""
    if math.isfinite(stamp) and received < stamp <= received + MAX_FUTURE_S:
        return stamp
    return received


def merged(candidates: Sequence[Tuple[Sequence[Point], TagGeometry]]) -> List[TagGeometry]:
    """Valid detections (corners, geometry) whose centres lie within AMBIGUOUS_PX of each other
    are one tag reported twice (two search windows, a re-detection): each such group becomes
    one, its corners averaged. The result does not depend on the input's order (grouped in the
    order of the centres)."""
    groups: List[List[Tuple[Sequence[Point], TagGeometry]]] = []
    for c in sorted(candidates, key=lambda c: (c[1].centre, c[1].side_px, c[1].yaw_rad)):
        group = next((k for k in groups if _near(k[0][1], c[1])), None)
        if group is None:
            groups.append([c])
        else:
            group.append(c)
    return [k[0][1] if len(k) == 1 else tag_geometry(
        [(sum(float(c[0][i][0]) for c in k) / len(k), sum(float(c[0][i][1]) for c in k) / len(k))
         for i in range(4)]) for k in groups]


def _near(a: TagGeometry, b: TagGeometry) -> bool:
    return math.hypot(a.centre[0] - b.centre[0], a.centre[1] - b.centre[1]) < AMBIGUOUS_PX


def age_ok(age: float, limit: float, strict: bool = False) -> bool:
    """An age within ``limit``, judged both ways: a negative age beyond MAX_FUTURE_S (arrival()
    may date a message up to that far after the node's clock) means the clock jumped back, and
    nothing from before a jump counts as recent."""
    if not -MAX_FUTURE_S <= age:
        return False
    return age < limit if strict else age <= limit


def zone_of(output: TetherOutput) -> Tuple[Zone, Zone, Zone]:
    """(zone_x, zone_y, zone) for the tether state: LOST unless the tag is in view."""
    if output.camera is None or output.mode != Mode.TRACKING:
        return Zone.LOST, Zone.LOST, Zone.LOST
    return output.camera.zone_x, output.camera.zone_y, output.camera.zone
