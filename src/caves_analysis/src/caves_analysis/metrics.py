"""The metrics of a run (metrics.json), from the bag's ground truth and tether states.

projected distance   U and S on the z = 0 plane: |(x_U, y_U) - (x_S, y_S)| (the paper's norm).
formation_broken     the distance ends above the break threshold (0.6 m by default) after its
                     last crossing, i.e. beyond it without coming back; or both cameras' line
                     of sight is lost for good (lost during the last `lost_for_good_s` of the run
                     and never regained).
recovery_time_s      from the first perturbation's start until the distance is back at its
                     pre-perturbation level (its maximum over the 2 s before, plus 5 cm) and stays
                     there to the end; 0 if it never left it; null if it never comes back or
                     there is no perturbation.
mission_completed    S came within `goal_radius_m` of its last waypoint and the formation held.
los_lost_s           per camera: time with line_of_sight false in tether_state.
settling_time_s      last time a robot's ground-truth planar speed exceeded 10 % of u_max
                     (0.01 m/s) or its yaw rate 25 % (0.05 rad/s): the paper's "velocities
                     converge". U's yaw keeps a small oscillation (about 0.03 rad/s): Table A1
                     has no linear yaw damping and the sim has no PX4 rate loop.
"""
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional

import numpy as np

from caves_analysis.bagio import Series, read_topics

TRUTH = {"auv": "/sim/auv/ground_truth", "asv": "/sim/asv/ground_truth"}
DISTURBANCE = {"auv": "/sim/auv/disturbance", "asv": "/sim/asv/disturbance"}
TETHER = {"auv": "/bluerov/tether_state", "asv": "/mallard/tether_state"}
PATH = "/mallard/path"
PRE_WINDOW_S = 2.0
RECOVERY_TOLERANCE_M = 0.05


@dataclass(frozen=True)
class MetricParams:
    break_distance_m: float = 0.6
    lost_for_good_s: float = 5.0
    goal_radius_m: float = 0.1
    u_max: float = 0.1
    u_max_yaw: float = 0.2


def _positions(series: Series) -> np.ndarray:
    return np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z]
                     for m in series.messages]).reshape(-1, 3)


def projected_distance(auv: np.ndarray, asv: np.ndarray) -> np.ndarray:
    n = min(len(auv), len(asv))
    return np.hypot(auv[:n, 0] - asv[:n, 0], auv[:n, 1] - asv[:n, 1])


def lost_time(stamps: np.ndarray, los: np.ndarray) -> float:
    """Seconds with line of sight false: each state holds until the next one."""
    if len(stamps) < 2:
        return 0.0
    dt = np.diff(stamps)
    return float(np.sum(dt[~los[:-1]]))


def lost_for_good(stamps: np.ndarray, los: np.ndarray, window_s: float) -> bool:
    """Line of sight false over the final window and not regained."""
    if len(stamps) == 0 or not np.any(stamps >= stamps[-1] - window_s) or los[-1]:
        return False
    seen = np.nonzero(los)[0]
    last_seen = stamps[seen[-1]] if len(seen) else -math.inf
    return stamps[-1] - last_seen >= window_s


def recovery_time(t: np.ndarray, d: np.ndarray, start: Optional[float]) -> Optional[float]:
    if start is None:
        return None
    before = d[(t >= start - PRE_WINDOW_S) & (t <= start)]
    level = (float(np.max(before)) if len(before) else float(d[np.searchsorted(t, start)])) \
        + RECOVERY_TOLERANCE_M
    after = t >= start
    above = np.nonzero(after & (d > level))[0]
    if len(above) == 0:
        return 0.0
    if above[-1] == len(d) - 1:
        return None
    return float(t[above[-1] + 1] - start)


def perturbation_start(series: Dict[str, Series]) -> Optional[float]:
    starts = []
    for robot, topic in DISTURBANCE.items():
        s = series.get(topic)
        if s is None:
            continue
        for stamp, m in zip(s.stamps, s.messages):
            f = m.wrench.force
            if abs(f.x) + abs(f.y) + abs(f.z) > 0.0:
                starts.append(stamp)
                break
    return min(starts) if starts else None


def compute_metrics(bag: Path, params: MetricParams = MetricParams()) -> Dict:
    topics = list(TRUTH.values()) + list(DISTURBANCE.values()) + list(TETHER.values()) + [PATH]
    series = read_topics(bag, topics, required=list(TRUTH.values()) + list(TETHER.values()))
    auv, asv = _positions(series[TRUTH["auv"]]), _positions(series[TRUTH["asv"]])
    t = series[TRUTH["auv"]].stamps[:min(len(auv), len(asv))]
    if len(t) < 2:
        raise ValueError("%s holds fewer than two ground-truth samples" % bag)
    d = projected_distance(auv, asv)
    los_lost, for_good = {}, []
    for robot, topic in TETHER.items():
        s = series[topic]
        los = np.array([m.line_of_sight for m in s.messages], dtype=bool)
        los_lost[robot] = lost_time(s.stamps, los)
        for_good.append(lost_for_good(s.stamps, los, params.lost_for_good_s))
    above = d > params.break_distance_m
    broken = bool(above[-1]) or all(for_good)
    start = perturbation_start(series)
    frame = float(np.median(np.diff(t)))
    goal_reached = False
    path = series[PATH].messages
    if path and path[-1].poses:
        goal = path[-1].poses[-1].pose.position
        goal_reached = bool(np.any(np.hypot(asv[:, 0] - goal.x, asv[:, 1] - goal.y)
                                   < params.goal_radius_m))
    settle = 0.0
    for topic in TRUTH.values():
        s = series[topic]
        busy = [stamp for stamp, m in zip(s.stamps, s.messages)
                if math.hypot(m.twist.twist.linear.x, m.twist.twist.linear.y) > 0.1 * params.u_max
                or abs(m.twist.twist.angular.z) > 0.25 * params.u_max_yaw]
        if busy:
            settle = max(settle, busy[-1] + frame - t[0])
    return {
        "max_projected_distance_m": float(np.max(d)),
        "final_projected_distance_m": float(d[-1]),
        "formation_broken": broken,
        "time_above_break_s": float(np.sum(above) * frame),
        "perturbation_start_s": start,
        "recovery_time_s": recovery_time(t, d, start),
        "mission_completed": goal_reached and not broken,
        "los_lost_s": los_lost,
        "settling_time_s": settle,
        "sim_time_s": float(t[-1] - t[0] + frame),
        "break_distance_m": params.break_distance_m,
    }
