"""A run's bag as arrays: ground truth, disturbances, tether states, S's detections and pose.

U's and S's ground truth are paired by their stamps (caves_analysis.pairing.exact), never by
position in the bag: an instant that either robot's topic lacks is left out of the metrics and
reported as a gap in ``coverage``.
"""
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from caves_analysis.bagio import Series, read_topics
from caves_analysis.pairing import Coverage, coverage, exact, period
from caves_common.config import ROBOTS, SIM_DISTURBANCE_TOPIC, SIM_TRUTH_TOPIC, VetConfig


@dataclass(frozen=True)
class Topics:
    """The analysed topics, named from the robots' identity in the run's configuration
    (caves_common.config.RobotConfig.topic): e.g. tether["auv"] = /bluerov/tether_state."""
    truth: Dict[str, str]
    disturbance: Dict[str, str]
    tether: Dict[str, str]
    path: str
    asv_pose: str
    asv_detections: str
    auv_depth: str

    @classmethod
    def of(cls, config: VetConfig, asv_pose: str = "") -> "Topics":
        """asv_pose: S's SLAM pose topic if not <S's namespace>/pose (asv.launch pose_topic)."""
        u, s = config.robot("auv"), config.robot("asv")
        return cls({r: SIM_TRUTH_TOPIC % r for r in ROBOTS},
                   {r: SIM_DISTURBANCE_TOPIC % r for r in ROBOTS},
                   {r: config.robot(r).topic("tether_state") for r in ROBOTS},
                   s.topic("path"), asv_pose or s.topic("pose"), s.topic("tag_detections"),
                   u.topic("depth"))

    @property
    def per_frame(self) -> List[str]:
        """The analysed topics a simulated run stamps once per camera frame."""
        return list(self.truth.values()) + list(self.disturbance.values()) + \
            list(self.tether.values()) + [self.asv_pose, self.asv_detections]


@dataclass
class Tether:
    t: np.ndarray
    zone: np.ndarray        # caves_msgs/TetherState zone constants
    los: np.ndarray         # bool
    error: np.ndarray       # (n, 2) normalised image error
    mode: Optional[np.ndarray] = None   # caves_msgs/TetherState mode constants


@dataclass
class RunData:
    t: np.ndarray                       # ground-truth stamps (s)
    position: Dict[str, np.ndarray]     # (n, 3) world
    velocity: Dict[str, np.ndarray]     # (n, 6) body frame [u v w p q r]
    force: Dict[str, np.ndarray]        # (n, 3) world, disturbance
    tether: Dict[str, Tether]
    goal: Optional[Tuple[float, float]]
    asv_pose: Tuple[np.ndarray, list]   # S's SLAM pose stamps and messages (for PnP)
    asv_detections: Tuple[np.ndarray, list]
    coverage: Dict[str, Coverage] = field(default_factory=dict)   # per analysed topic
    stamps: Dict[str, np.ndarray] = field(default_factory=dict)   # of each per-frame topic

    @property
    def gaps(self) -> int:
        """Gaps over all analysed topics: a complete run has none."""
        return sum(len(c.gaps) for c in self.coverage.values())

    @property
    def projected_distance(self) -> np.ndarray:
        u, s = self.position["auv"], self.position["asv"]
        return np.hypot(u[:, 0] - s[:, 0], u[:, 1] - s[:, 1])

    def perturbation_interval(self) -> Optional[Tuple[float, float]]:
        """First to last instant with a non-zero disturbance on either robot."""
        active = np.zeros(len(self.t), dtype=bool)
        for f in self.force.values():
            active |= np.nansum(np.abs(f), axis=1) > 0.0
        if not np.any(active):
            return None
        idx = np.nonzero(active)[0]
        return float(self.t[idx[0]]), float(self.t[idx[-1]])

    @classmethod
    def load(cls, bag: Path, topics: Topics) -> "RunData":
        per_frame = topics.per_frame
        s = read_topics(bag, per_frame + [topics.path],
                        required=list(topics.truth.values()) + list(topics.tether.values()))
        for topic in topics.tether.values():
            s[topic] = frame_answers(s[topic])
        truth = topics.truth
        iu, is_ = exact(s[truth["auv"]].stamps, s[truth["asv"]].stamps)
        if len(iu) < 2:
            raise ValueError("%s holds fewer than two instants with both robots' ground truth"
                             % bag)
        t = s[truth["auv"]].stamps[iu]
        frame = period(t)
        position, velocity, force, tether = {}, {}, {}, {}
        for r, index in (("auv", iu), ("asv", is_)):
            msgs = [s[truth[r]].messages[i] for i in index]
            position[r] = np.array([[m.pose.pose.position.x, m.pose.pose.position.y,
                                     m.pose.pose.position.z] for m in msgs])
            velocity[r] = np.array([[m.twist.twist.linear.x, m.twist.twist.linear.y,
                                     m.twist.twist.linear.z, m.twist.twist.angular.x,
                                     m.twist.twist.angular.y,
                                     m.twist.twist.angular.z] for m in msgs])
            force[r] = disturbance_at(t, s[topics.disturbance[r]])
            tether[r] = tether_of(s[topics.tether[r]])
        cover = {topic: coverage(topic, s[topic].stamps, frame) for topic in per_frame
                 if len(s[topic].stamps)}
        pose, detections = s[topics.asv_pose], s[topics.asv_detections]
        return cls(t, position, velocity, force, tether, goal_of(s[topics.path]),
                   (pose.stamps, pose.messages), (detections.stamps, detections.messages), cover,
                   {topic: s[topic].stamps for topic in per_frame})


def frame_answers(series: Series) -> Series:
    """A tether state topic without the watchdog's STALE states: those answer no camera frame
    (TetherEnd.update never gives STALE), though under simulated time they are stamped with the
    clock, which stands at a frame's instant (at the start of a run with --fcu mavlink, before
    the first detection array, the watchdog spoke at t = 0 beside frame 0's answer)."""
    keep = [i for i, m in enumerate(series.messages) if m.mode != m.STALE]
    return Series(series.topic, series.stamps[keep], [series.messages[i] for i in keep])


def disturbance_at(t: np.ndarray, series: Series) -> np.ndarray:
    """(n, 3) world force at the instants t, by exact stamp; NaN where the topic has none (an
    empty topic: no disturbance was recorded at all, i.e. none is known)."""
    out = np.full((len(t), 3), np.nan)
    it, iw = exact(t, series.stamps)
    for i, j in zip(it, iw):
        f = series.messages[j].wrench.force
        out[i] = (f.x, f.y, f.z)
    return out


def tether_of(series: Series) -> Tether:
    m = series.messages
    return Tether(series.stamps, np.array([x.zone for x in m], dtype=int),
                  np.array([x.line_of_sight for x in m], dtype=bool),
                  np.array([[x.error_x, x.error_y] for x in m]).reshape(-1, 2),
                  np.array([x.mode for x in m], dtype=int))


def goal_of(path: Series) -> Optional[Tuple[float, float]]:
    """S's last waypoint, from the last nav_msgs/Path published."""
    if path.messages and path.messages[-1].poses:
        p = path.messages[-1].poses[-1].pose.position
        return (p.x, p.y)
    return None


def intervals(t: np.ndarray, flag: np.ndarray) -> List[Tuple[float, float]]:
    """[start, end) intervals where flag holds, each sample holding until the next."""
    out, start = [], None
    for i, f in enumerate(flag):
        if f and start is None:
            start = t[i]
        if not f and start is not None:
            out.append((float(start), float(t[i])))
            start = None
    if start is not None:
        out.append((float(start), float(t[-1])))
    return out
