"""A run's bag as arrays: ground truth, disturbances, tether states, S's detections and pose."""
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from caves_analysis.bagio import Series, read_topics

ROBOTS = ("auv", "asv")
TRUTH = {"auv": "/sim/auv/ground_truth", "asv": "/sim/asv/ground_truth"}
DISTURBANCE = {"auv": "/sim/auv/disturbance", "asv": "/sim/asv/disturbance"}
TETHER = {"auv": "/bluerov/tether_state", "asv": "/mallard/tether_state"}
PATH = "/mallard/path"
ASV_POSE = "/mallard/pose"
ASV_DETECTIONS = "/mallard/tag_detections"


@dataclass
class Tether:
    t: np.ndarray
    zone: np.ndarray        # caves_msgs/TetherState zone constants
    los: np.ndarray         # bool
    error: np.ndarray       # (n, 2) normalised image error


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

    @property
    def projected_distance(self) -> np.ndarray:
        u, s = self.position["auv"], self.position["asv"]
        return np.hypot(u[:, 0] - s[:, 0], u[:, 1] - s[:, 1])

    def perturbation_interval(self) -> Optional[Tuple[float, float]]:
        """First to last instant with a non-zero disturbance on either robot."""
        active = np.zeros(len(self.t), dtype=bool)
        for f in self.force.values():
            if len(f) == len(self.t):
                active |= np.abs(f).sum(axis=1) > 0.0
        if not np.any(active):
            return None
        idx = np.nonzero(active)[0]
        return float(self.t[idx[0]]), float(self.t[idx[-1]])

    @classmethod
    def load(cls, bag: Path) -> "RunData":
        topics = list(TRUTH.values()) + list(DISTURBANCE.values()) + list(TETHER.values()) + \
            [PATH, ASV_POSE, ASV_DETECTIONS]
        s = read_topics(bag, topics, required=list(TRUTH.values()) + list(TETHER.values()))
        n = min(len(s[TRUTH[r]].messages) for r in ROBOTS)
        if n < 2:
            raise ValueError("%s holds fewer than two ground-truth samples" % bag)
        position, velocity, force, tether = {}, {}, {}, {}
        for r in ROBOTS:
            msgs = s[TRUTH[r]].messages[:n]
            position[r] = np.array([[m.pose.pose.position.x, m.pose.pose.position.y,
                                     m.pose.pose.position.z] for m in msgs])
            velocity[r] = np.array([[m.twist.twist.linear.x, m.twist.twist.linear.y,
                                     m.twist.twist.linear.z, m.twist.twist.angular.x,
                                     m.twist.twist.angular.y, m.twist.twist.angular.z] for m in msgs])
            fm = s[DISTURBANCE[r]].messages[:n]
            force[r] = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]
                                 for m in fm]).reshape(-1, 3)
            tether[r] = tether_of(s[TETHER[r]])
        return cls(s[TRUTH["auv"]].stamps[:n], position, velocity, force, tether, goal_of(s[PATH]),
                   (s[ASV_POSE].stamps, s[ASV_POSE].messages),
                   (s[ASV_DETECTIONS].stamps, s[ASV_DETECTIONS].messages))


def tether_of(series: Series) -> Tether:
    m = series.messages
    return Tether(series.stamps, np.array([x.zone for x in m], dtype=int),
                  np.array([x.line_of_sight for x in m], dtype=bool),
                  np.array([[x.error_x, x.error_y] for x in m]).reshape(-1, 2))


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
