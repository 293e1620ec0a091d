"""The paper's kind of figures, as PNG files (matplotlib, no display needed):
trajectories  xy paths of U and S (fig:dis_sim), the perturbation stretch shaded;
distance      projected distance over time with the 0.2 m and break thresholds;
tether        each robot's zone over time with its line-of-sight losses shaded, and the phases
              of its recovery (predicting, searching) marked;
velocities    the body-frame velocities of both robots (fig:convergence).
"""
from pathlib import Path
from typing import Dict, Optional, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from caves_analysis.run_data import RunData, intervals  # noqa: E402
from caves_common.config import BREAK_DISTANCE_M, ROBOTS  # noqa: E402
from caves_common.tether_state import Mode, Zone  # noqa: E402

COLOURS = {"auv": "tab:blue", "asv": "tab:orange"}
NAMES = {"auv": "U (BlueROV2)", "asv": "S (MallARD)"}
ZONES = tuple(z.name.lower() for z in Zone)
# the modes of the recovery, and how the tether figure marks them
RECOVERY_PHASES = {Mode.PREDICTING: "tab:cyan", Mode.SEARCHING: "tab:purple"}


def _shade(ax, span: Optional[Sequence[float]], label: str = "perturbation") -> None:
    if span is not None:
        ax.axvspan(span[0], span[1], color="gold", alpha=0.35, label=label)


def trajectories(run: RunData, path: Path, title: str = "") -> Path:
    fig, ax = plt.subplots(figsize=(5.5, 6))
    span = run.perturbation_interval()
    for r in ROBOTS:
        p = run.position[r]
        ax.plot(p[:, 0], p[:, 1], color=COLOURS[r], label=NAMES[r])
        ax.plot(p[0, 0], p[0, 1], "o", color=COLOURS[r])
        if span is not None:
            on = (run.t >= span[0]) & (run.t <= span[1])
            ax.plot(p[on, 0], p[on, 1], color="gold", linewidth=6, alpha=0.6,
                    label="perturbed" if r == "auv" else None)
    if run.goal is not None:
        ax.plot(*run.goal, "k*", markersize=12, label="S's last waypoint")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or "trajectories on the z = 0 plane")
    return _save(fig, path)


def distance(run: RunData, path: Path, break_m: float = BREAK_DISTANCE_M, title: str = "") -> Path:
    fig, ax = plt.subplots(figsize=(7, 3))
    _shade(ax, run.perturbation_interval())
    ax.plot(run.t, run.projected_distance, color="k", label="projected distance")
    ax.axhline(break_m, color="tab:red", linestyle="--", label="break (%.1f m)" % break_m)
    ax.axhline(0.2, color="tab:green", linestyle=":", label="0.2 m")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("m")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or "projected distance of U and S")
    return _save(fig, path)


def tether(run, path: Path, title: str = "") -> Path:
    """Of a RunData or FieldRun: the robots whose tether states it holds."""
    robots = [r for r in ROBOTS if r in run.tether]
    fig, axes = plt.subplots(len(robots), 1, figsize=(7, 2 * len(robots)), sharex=True,
                             squeeze=False)
    axes = axes[:, 0]
    for ax, r in zip(axes, robots):
        s = run.tether[r]
        for i, (a, b) in enumerate(intervals(s.t, ~s.los)):
            ax.axvspan(a, b, color="tab:red", alpha=0.2,
                       label="line of sight lost" if i == 0 else None)
        for mode, colour in RECOVERY_PHASES.items():
            if s.mode is None:
                break
            for i, (a, b) in enumerate(intervals(s.t, s.mode == mode)):
                ax.axvspan(a, b, ymin=0.0, ymax=0.12, color=colour, alpha=0.8,
                           label="recovery: %s" % mode.name.lower() if i == 0 else None)
        ax.step(s.t, s.zone, where="post", color=COLOURS[r])
        ax.set_yticks(range(len(ZONES)))
        ax.set_yticklabels(ZONES, fontsize=8)
        ax.set_ylim(-0.5, 3.5)
        ax.set_ylabel(NAMES[r].split()[0])
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title or "tether zone and line of sight")
    return _save(fig, path)


def velocities(run: RunData, path: Path, title: str = "") -> Path:
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    labels = ("u (x)", "v (y)", "w (z)", "p (roll)", "q (pitch)", "r (yaw)")
    for ax, r in zip(axes, ROBOTS):
        v = run.velocity[r]
        for i in (range(6) if r == "auv" else (0, 1, 5)):
            ax.plot(run.t, v[:, i], label=labels[i], linewidth=1)
        ax.set_ylabel("%s\nm/s, rad/s" % NAMES[r].split()[0])
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title or "body-frame velocities")
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def all_figures(run: RunData, directory: Path, break_m: float = BREAK_DISTANCE_M,
                title: str = "") -> Dict[str, Path]:
    directory = Path(directory)
    prefix = "%s: " % title if title else ""
    return {
        "trajectories": trajectories(run, directory / "trajectories.png", prefix + "trajectories"),
        "distance": distance(run, directory / "distance.png", break_m,
                             prefix + "projected distance"),
        "tether": tether(run, directory / "tether.png", prefix + "tether zone and line of sight"),
        "velocities": velocities(run, directory / "velocities.png", prefix + "velocities"),
    }


def field_overview(run, rec, distance_m, path: Path, break_m: float = BREAK_DISTANCE_M,
                   title: str = "") -> Path:
    """A run on the robots (field_run.FieldRun): S's SLAM path with U's PnP reconstruction, and
    their estimated projected distance while S saw U."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5))
    s = run.asv_xy()
    ax.plot(s[:, 0], s[:, 1], color=COLOURS["asv"], label=NAMES["asv"] + ", SLAM")
    ax.plot(rec.position[:, 0], rec.position[:, 1], ".", markersize=2, color=COLOURS["auv"],
            label=NAMES["auv"] + ", PnP from S")
    if run.goal is not None:
        ax.plot(*run.goal, "k*", markersize=10, label="S's last waypoint")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    bx.plot(rec.t, distance_m, ".", markersize=2, color="tab:green")
    bx.axhline(break_m, color="tab:red", linestyle="--", label="break (%.1f m)" % break_m)
    bx.set_xlabel("time (s)")
    bx.set_ylabel("estimated projected distance (m)")
    bx.grid(True, alpha=0.3)
    bx.legend(fontsize=8)
    fig.suptitle(title or "run on the robots")
    return _save(fig, path)
