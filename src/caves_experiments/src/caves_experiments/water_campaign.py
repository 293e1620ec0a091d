"""Formation survival against the water: the push campaign (caves_experiments.campaign) repeated
in each water preset, from clear to very murky, and the water at which each controller breaks.

A controller "breaks" in the first water (by beam attenuation c) in which it keeps the formation
in fewer than half of the pushes; the figure shows survival with its Wilson 95 % interval
against c for VET with its recovery, the paper's VET and the baseline.
"""
from pathlib import Path
from typing import Dict, List, Optional

from caves_experiments.campaign import SIM_CONFIG, run_campaign
from caves_experiments.campaign_rows import LABELS
from caves_sim.sim_config import load_sim_config

WATERS = ("tank", "clear_pond", "murky_pond", "very_murky")
BREAKS_BELOW = 0.5   # survival under this: the controller has lost the tether in that water


def survival_by_water(scenario: Path, trials: int, jobs: int, out: Path, seed: int,
                      camera_mode: str = "", waters=WATERS,
                      known: Optional[Dict[str, Dict]] = None) -> Dict[str, Dict]:
    """water -> the campaign's summary (campaign.summary); ``known``: summaries already run."""
    results = dict(known or {})
    for water in waters:
        if water not in results:
            print("water campaign: %s, %d pushes" % (water, trials), flush=True)
            _, results[water] = run_campaign(scenario, trials, jobs, out / water, seed,
                                             camera_mode=camera_mode, water=water)
    return {w: results[w] for w in waters}


def breaking_water(results: Dict[str, Dict]) -> Dict[str, Optional[str]]:
    """controller -> the first water (in the order given, clear to murky) where it breaks."""
    out: Dict[str, Optional[str]] = {}
    for label in LABELS:
        out[label] = next((w for w, s in results.items() if s[label]["survival"] is not None
                           and s[label]["survival"] < BREAKS_BELOW), None)
    return out


def summary_lines(results: Dict[str, Dict]) -> List[str]:
    sim = load_sim_config(str(SIM_CONFIG))
    lines = []
    for water, s in results.items():
        c = sim.water(water).beam_attenuation_per_m
        lines.append("%-11s c %.2f/m: %s" % (water, c, ", ".join(
            "%s %d/%d" % (label, s[label]["kept"], s[label]["runs"]) for label in LABELS)))
    for label, broken in breaking_water(results).items():
        lines.append("%s breaks %s" % (label, "in %s" % broken if broken else "in none of them"))
    return lines


def water_plot(results: Dict[str, Dict], path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    sim = load_sim_config(str(SIM_CONFIG))
    c = [sim.water(w).beam_attenuation_per_m for w in results]
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for label in LABELS:
        rate = [s[label]["survival"] for s in results.values()]
        low = [r - s[label]["survival_ci95"][0] for r, s in zip(rate, results.values())]
        high = [s[label]["survival_ci95"][1] - r for r, s in zip(rate, results.values())]
        ax.errorbar(c, rate, yerr=[low, high], marker="o", capsize=3, label=label)
    for x, water in zip(c, results):
        ax.annotate(water, (x, 0.02), fontsize=7, rotation=90, va="bottom")
    ax.set_xscale("log")
    ax.set_xlabel("beam attenuation c (1/m), log scale")
    ax.set_ylabel("formation kept")
    ax.set_ylim(-0.02, 1.05)
    ax.axhline(BREAKS_BELOW, color="grey", lw=0.5, ls=":")
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title("Survival of exp2's pushes against the water")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(str(path), dpi=110)
    plt.close(fig)
    return path
