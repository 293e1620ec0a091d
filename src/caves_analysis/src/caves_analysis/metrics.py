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
topics               per analysed topic: samples, nominal period and gaps (caves_analysis.pairing);
                     `gaps` counts them over all topics. Metrics use only instants that both
                     robots' ground truth holds (paired by stamp), and time is never carried
                     across a gap (lost_time).
settling_time_s      last time a robot's ground-truth planar speed exceeded 10 % of u_max
                     (0.01 m/s) or its yaw rate 25 % (0.05 rad/s): the paper's "velocities
                     converge". U's yaw keeps a small oscillation (about 0.03 rad/s): Table A1
                     has no linear yaw damping and the sim has no PX4 rate loop.
"""
import math
from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np

from caves_analysis.pairing import held_intervals, period
from caves_analysis.run_data import RunData
from caves_common.config import BREAK_DISTANCE_M, VetConfig

PRE_WINDOW_S = 2.0
RECOVERY_TOLERANCE_M = 0.05


@dataclass(frozen=True)
class MetricParams:
    break_distance_m: float = BREAK_DISTANCE_M
    lost_for_good_s: float = 5.0
    goal_radius_m: float = 0.1
    u_max: float = 0.1       # planar, m/s: the settling threshold's scale (config/vet.yaml's)
    u_max_yaw: float = 0.2   # rad/s

    @classmethod
    def of(cls, config: VetConfig, break_distance_m: float) -> "MetricParams":
        """The robots' own limits from their configuration (S's planar limits equal U's: the
        configuration refuses anything else)."""
        u_max = config.auv.u_max
        return cls(break_distance_m=break_distance_m, u_max=u_max["x"], u_max_yaw=u_max["yaw"])


def lost_time(stamps: np.ndarray, los: np.ndarray) -> float:
    """Seconds with line of sight false: each state holds until the next one, but not across a
    gap in the topic (unknown there, so not counted either way)."""
    if len(stamps) < 2:
        return 0.0
    dt = held_intervals(stamps, period(stamps))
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


def metrics_of(run: RunData, params: MetricParams = MetricParams()) -> Dict:
    t, d = run.t, run.projected_distance
    los_lost, for_good = {}, []
    for robot, tether in run.tether.items():
        los_lost[robot] = lost_time(tether.t, tether.los)
        for_good.append(lost_for_good(tether.t, tether.los, params.lost_for_good_s))
    above = d > params.break_distance_m
    broken = bool(above[-1]) or all(for_good)
    interval = run.perturbation_interval()
    start = interval[0] if interval else None
    frame = float(np.median(np.diff(t)))
    goal_reached = run.goal is not None and bool(np.any(np.hypot(
        run.position["asv"][:, 0] - run.goal[0], run.position["asv"][:, 1] - run.goal[1])
        < params.goal_radius_m))
    settle = 0.0
    for v in run.velocity.values():
        busy = np.nonzero((np.hypot(v[:, 0], v[:, 1]) > 0.1 * params.u_max)
                          | (np.abs(v[:, 5]) > 0.25 * params.u_max_yaw))[0]
        if len(busy):
            settle = max(settle, float(t[busy[-1]] + frame - t[0]))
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
        "samples": int(len(t)),
        "gaps": run.gaps,
        "topics": {topic: c.as_dict() for topic, c in run.coverage.items()},
    }
