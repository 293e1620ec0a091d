"""A campaign's statistics: formation survival with its Wilson interval, recovery times, the
survival figure."""
import math
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from caves_experiments.campaign_rows import FORCE_RANGE_N, LABELS

COLOURS = {"vet": "tab:blue", "vet_paper": "tab:green", "baseline": "tab:red"}


def survival_plot(rows: List[Dict], path: Path, bins: int = 4) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    edges = np.linspace(*FORCE_RANGE_N, bins + 1)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for controller in LABELS:
        colour = COLOURS[controller]
        rates, centres, counts = [], [], []
        for lo, hi in zip(edges[:-1], edges[1:]):
            done = [r for r in rows if r["controller"] == controller and r["status"] == "ok"
                    and lo <= r["force_n"] < hi + (1e-9 if hi == edges[-1] else 0.0)]
            if done:
                rates.append(np.mean([not r["formation_broken"] for r in done]))
                centres.append((lo + hi) / 2)
                counts.append(len(done))
        ax.plot(centres, rates, "o-", color=colour, label={
            "vet": "VET with recovery", "vet_paper": "VET, the paper's (recovery off)",
            "baseline": "baseline (Yao et al.)"}[controller])
        for x, y, n in zip(centres, rates, counts):
            ax.annotate("n=%d" % n, (x, y), textcoords="offset points", xytext=(0, 6), fontsize=7,
                        ha="center", color=colour)
    ax.set_xlabel("perturbation force on U (N, for 2 s)")
    ax.set_ylabel("formation survival rate")
    ax.set_ylim(-0.05, 1.1)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def wilson(kept: int, n: int, z: float = 1.96) -> Tuple[float, float]:
    """Wilson score interval of a proportion kept / n (95 % for z = 1.96)."""
    if n == 0:
        return (0.0, 1.0)
    p = kept / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def summary(rows: List[Dict]) -> Dict[str, Dict]:
    """Per controller: runs, kept, survival with its Wilson interval, recovery median and p90
    (over the kept runs that had a perturbation to recover from)."""
    out = {}
    for controller in LABELS:
        done = [r for r in rows if r["controller"] == controller and r["status"] == "ok"]
        kept = [r for r in done if not r["formation_broken"]]
        rec = [float(r["recovery_time_s"]) for r in kept if r["recovery_time_s"] not in (None, "")]
        low, high = wilson(len(kept), len(done))
        out[controller] = {
            "runs": len(done), "kept": len(kept),
            "survival": len(kept) / len(done) if done else None, "survival_ci95": [low, high],
            "recovery_median_s": float(np.median(rec)) if rec else None,
            "recovery_p90_s": float(np.percentile(rec, 90)) if rec else None}
    return out


def _seconds(value: Optional[float]) -> str:
    return "-" if value is None else "%.1f s" % value


def summary_lines(s: Dict[str, Dict]) -> List[str]:
    lines = []
    for controller, v in s.items():
        lines.append("%-9s formation kept in %d of %d runs (%s, 95 %% CI %.0f-%.0f %%), recovery "
                     "median %s, p90 %s" % (
                         controller, v["kept"], v["runs"],
                         "-" if v["survival"] is None else "%.0f %%" % (100 * v["survival"]),
                         100 * v["survival_ci95"][0], 100 * v["survival_ci95"][1],
                         _seconds(v["recovery_median_s"]), _seconds(v["recovery_p90_s"])))
    return lines
