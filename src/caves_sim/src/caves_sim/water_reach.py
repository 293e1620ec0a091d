"""Whether a water lets each camera read the other's tag with U at its depth setpoint
(docs/simulation.md, "How deep U can hold in a given water").

With the robots aligned (caves_control.connectivity.aligned_offset) each view is vertical, so its
length r changes one for one with U's depth d. A view is kept while its optical depth c r is
within the reach of the measured curve (cameras.water_detection): the largest c r at which the
detector still reads the tag in KEPT_RATE of the frames.
"""
import sys
from typing import Dict, Optional, Sequence

import numpy as np

from caves_common.config import VetConfig
from caves_common.frames import Pose
from caves_control.connectivity import aligned_offset
from caves_sim.sim_config import SimConfig
from caves_sim.water import Water

KEPT_RATE = 0.95   # the detection rate below which a view counts as lost
ROBOT_NAMES = {"auv": "U", "asv": "S"}


def aligned_view_lengths(config: VetConfig) -> Dict[str, float]:
    """Each robot's camera to the other's tag (m), U at its depth setpoint under S, aligned."""
    u = Pose(np.eye(3), np.array([0.0, 0.0, config.auv.setpoint[0]]))
    s = Pose(np.eye(3), np.append(aligned_offset(config), 0.0))
    poses = {"auv": u, "asv": s}
    lengths = {}
    for viewer, target in (("auv", "asv"), ("asv", "auv")):
        camera = poses[viewer].compose(config.robot(viewer).camera_mount).translation
        tag = poses[target].compose(config.robot(target).tag_mount).translation
        lengths[viewer] = float(np.linalg.norm(camera - tag))
    return lengths


def reach(curve: Sequence[Sequence[float]]) -> float:
    """The largest optical depth before the curve's rate first falls under KEPT_RATE."""
    if curve[0][1] < KEPT_RATE:
        return 0.0
    for (lo, r_lo), (hi, r_hi) in zip(curve, curve[1:]):
        if r_hi < KEPT_RATE:   # linear between the points, as rate_at interpolates
            return lo + (hi - lo) * (r_lo - KEPT_RATE) / (r_lo - r_hi)
    return float("inf")


def water_warning(config: VetConfig, sim: SimConfig, water: Water) -> Optional[str]:
    """A sentence naming each view the water leaves unreadable at U's depth setpoint and the
    depth that would keep it, or None when both views are within reach."""
    c = water.beam_attenuation_per_m
    depth = -config.auv.setpoint[0]
    lost: Dict[str, str] = {}
    for robot, length in aligned_view_lengths(config).items():
        limit = reach(sim.cameras.water_detection[robot])
        if c * length > limit:
            lost[robot] = ("%s's view, %.2f m long, is c r = %.1f, past the detector's %.1f (U "
                           "at most %.2f m deep keeps it)"
                           % (ROBOT_NAMES[robot], length, c * length, limit,
                              depth - length + limit / c))
    if not lost:
        return None
    if len(lost) == 2:
        outcome = "both views fade"
    elif "auv" in lost:
        outcome = "S's view alone remains, on which only VET with recovery holds the formation"
    else:
        outcome = "U's view alone remains"
    return ("water %s (c = %.2f 1/m), U held %.2f m deep (auv.setpoint.z): %s; %s "
            "(docs/simulation.md, \"How deep U can hold in a given water\")"
            % (water.name, c, depth, "; ".join(lost.values()), outcome))


def warn_of_water(config: VetConfig, sim: SimConfig, water: Water) -> None:
    """water_warning() on stderr, if any (a run or campaign in such water is allowed: the
    survival figure needs it)."""
    warning = water_warning(config, sim, water)
    if warning:
        print("warning: " + warning, file=sys.stderr)
