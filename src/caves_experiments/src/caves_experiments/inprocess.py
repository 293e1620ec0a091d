"""The in-process engine's evidence: a caves_sim.closed_loop trace as the RunData a complete bag of
the same run would give (ground truth and tether states), for the same metrics code."""
import numpy as np

from caves_analysis.run_data import RunData, Tether
from caves_common.config import ROBOTS
from caves_sim.closed_loop import Trace


def run_data_of(trace: Trace) -> RunData:
    t = np.array(trace.time)
    eta = {"auv": np.array(trace.auv), "asv": np.array(trace.asv)}
    tether = {}
    for r in ROBOTS:
        s = np.array(trace.tether[r], dtype=float).reshape(-1, 4)   # zone, mode, error x, y
        tether[r] = Tether(t, s[:, 0].astype(int), np.array(trace.los[r], dtype=bool),
                           s[:, 2:4], s[:, 1].astype(int))
    return RunData(t, {r: eta[r][:, :3] for r in ROBOTS},
                   {r: np.array(trace.velocity[r]) for r in ROBOTS},
                   {r: np.array(trace.force[r], dtype=float).reshape(-1, 3) for r in ROBOTS},
                   tether, trace.goal, (np.zeros(0), []), (np.zeros(0), []))
