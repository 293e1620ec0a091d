"""Formation survival against the water: the push campaign (caves_experiments.campaign) repeated
in each water preset, from clear to very murky, and the water at which each controller breaks.

A controller "breaks" in the first water (by beam attenuation c) in which it keeps the formation
in fewer than half of the pushes; the figure shows survival with its Wilson 95 % interval
against c for VET with its recovery, the paper's VET and the baseline.

The presets are a factor of 2-4 apart in c, too coarse to say where a controller breaks: the
last water it holds and the first it breaks in are bisected (in log c) until they are at most
REFINE_RATIO apart, each new water a campaign of the same pushes.
"""
import dataclasses
import math
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple, Union

from caves_experiments.campaign import SIM_CONFIG, run_campaign
from caves_experiments.campaign_rows import LABELS
from caves_sim.sim_config import SimConfig, load_sim_config
from caves_sim.water import Water

WATERS = ("tank", "clear_pond", "murky_pond", "very_murky")
BREAKS_BELOW = 0.5   # survival under this: the controller has lost the tether in that water
# The break is located to within this ratio of c. The geometric cameras' detection curve is
# measured in steps of 0.5 in c r (config/sim.yaml), 11-17 % of c r where the robots' views fade
# (c r 3-4.5): a finer bisection would resolve the curve's interpolation, not the robots.
REFINE_RATIO = 1.2
REFINED = "c="   # a bisected water's name: c=<beam attenuation per metre>


def attenuation(water: str, sim: SimConfig) -> float:
    """c of a preset or of a bisected water (refined_name)."""
    if water.startswith(REFINED):
        return float(water[len(REFINED):])
    return sim.water(water).beam_attenuation_per_m


def refined_name(c: float) -> str:
    return "%s%.2f" % (REFINED, c)


def describe(water: str, sim: SimConfig) -> str:
    c = attenuation(water, sim)
    return "c %.2f/m" % c if water.startswith(REFINED) else "%s (c %.2f/m)" % (water, c)


def between(clearer: Water, c: float) -> Dict[str, float]:
    """A water of beam attenuation c otherwise like `clearer`, its backscatter scaled with c
    (beta_B = c by default, caves_sim.water)."""
    water = {k: v for k, v in dataclasses.asdict(clearer).items() if k != "name"}
    water["backscatter_per_m"] *= c / clearer.beam_attenuation_per_m
    water["beam_attenuation_per_m"] = c
    return water


def broken(summary: Dict, label: str) -> bool:
    """The controller kept the formation in fewer than BREAKS_BELOW of the pushes."""
    survival = summary[label]["survival"]
    return survival is not None and survival < BREAKS_BELOW


def bracket(results: Dict[str, Dict], c: Dict[str, float], label: str
            ) -> Optional[Tuple[Optional[str], str]]:
    """(the last water the controller holds, the first it breaks in), in order of c: None if it
    breaks in none; (None, the clearest) if it breaks already there."""
    ordered = sorted(results, key=lambda w: c[w])
    for i, water in enumerate(ordered):
        if broken(results[water], label):
            return (ordered[i - 1] if i > 0 else None), water
    return None


def next_water(results: Dict[str, Dict], c: Dict[str, float]) -> Optional[float]:
    """c of the next water to run: the geometric middle of the first controller's bracket wider
    than REFINE_RATIO, or None when every break is located."""
    for label in LABELS:
        ends = bracket(results, c, label)
        if ends and ends[0] and c[ends[1]] / c[ends[0]] > REFINE_RATIO:
            return math.sqrt(c[ends[0]] * c[ends[1]])
    return None


def survival_by_water(scenario: Path, trials: int, jobs: int, out: Path, seed: int,
                      camera_mode: str = "", waters: Sequence[str] = WATERS,
                      known: Optional[Dict[str, Dict]] = None) -> Dict[str, Dict]:
    """water -> the campaign's summary (campaign.summary), in order of c: the presets given and
    the waters bisected between them; ``known``: summaries already run."""
    sim = load_sim_config(str(SIM_CONFIG))
    results = dict(known or {})

    def campaign(name: str, water: Union[str, Dict[str, float]]) -> None:
        print("water campaign: %s, %d pushes" % (name, trials), flush=True)
        _, results[name] = run_campaign(scenario, trials, jobs, out / name, seed,
                                        camera_mode=camera_mode, water=water)

    for water in waters:
        if water not in results:
            campaign(water, water)
    c = {w: attenuation(w, sim) for w in results}
    while True:
        middle = next_water(results, c)
        if middle is None:
            break
        name = refined_name(middle)
        if name in results:   # a bracket narrower than the names' 0.01/m (c of a few 0.01/m)
            break
        c[name] = attenuation(name, sim)
        base = max((w for w in waters if c[w] < c[name]), key=lambda w: c[w])
        campaign(name, between(sim.water(base), c[name]))
    return {w: results[w] for w in sorted(results, key=lambda w: c[w])}


def breaking_water(results: Dict[str, Dict]) -> Dict[str, Optional[str]]:
    """controller -> the first water (in the order given, clear to murky) where it breaks."""
    out: Dict[str, Optional[str]] = {}
    for label in LABELS:
        out[label] = next((w for w, s in results.items() if broken(s, label)), None)
    return out


def summary_lines(results: Dict[str, Dict]) -> List[str]:
    sim = load_sim_config(str(SIM_CONFIG))
    lines = []
    for water, s in results.items():
        lines.append("%-11s c %.2f/m: %s" % (water, attenuation(water, sim), ", ".join(
            "%s %d/%d" % (label, s[label]["kept"], s[label]["runs"]) for label in LABELS)))
    c = {w: attenuation(w, sim) for w in results}
    for label in LABELS:
        ends = bracket(results, c, label)
        if ends is None:
            lines.append("%s breaks in none of them" % label)
        elif ends[0] is None:
            lines.append("%s breaks in %s" % (label, describe(ends[1], sim)))
        else:
            lines.append("%s breaks in %s, holds in %s" % (label, describe(ends[1], sim),
                                                           describe(ends[0], sim)))
    return lines


def water_plot(results: Dict[str, Dict], path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    sim = load_sim_config(str(SIM_CONFIG))
    c = [attenuation(w, sim) for w in results]
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for label in LABELS:
        rate = [s[label]["survival"] for s in results.values()]
        low = [r - s[label]["survival_ci95"][0] for r, s in zip(rate, results.values())]
        high = [s[label]["survival_ci95"][1] - r for r, s in zip(rate, results.values())]
        ax.errorbar(c, rate, yerr=[low, high], marker="o", capsize=3, label=label)
    for x, water in zip(c, results):
        if not water.startswith(REFINED):   # the presets by name; bisected waters by c alone
            ax.annotate(water, (x, 0.02), fontsize=7, rotation=90, va="bottom")
    ax.set_xscale("log")
    ax.set_xlabel("beam attenuation c (1/m), log scale")
    ax.set_ylabel("formation kept")
    ax.set_ylim(-0.02, 1.05)
    ax.axhline(BREAKS_BELOW, color="grey", lw=0.5, ls=":")
    ax.legend(loc="lower left", bbox_to_anchor=(0.1, 0.0), fontsize=8)   # clear of the names
    ax.set_title("Survival of exp2's pushes against the water")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(str(path), dpi=110)
    plt.close(fig)
    return path
