"""./caves campaign SCENARIO.yaml --trials N --jobs J --out DIR [--seed S] [--engine E]
                   [--cluster A]

The evidence the paper's single runs lack: N randomised variants of a scenario (perturbation
magnitude, direction and timing; a camera-dropout burst on U in half of them; the world's seed),
each run with VET (with its recovery), the paper's VET (recovery off) and the baseline, J at a
time. Engines: inprocess (default: the same pure classes in one process, caves_sim.closed_loop,
judged by the same metrics code) or ros (full runs, each on its own roscore). Writes
DIR/campaign.csv (one row per run, failed runs with their log path), DIR/survival.png
(formation-survival rate against perturbation size) and a summary (survival with its Wilson 95 %
interval, recovery time median and p90). Reproducible from --seed: each trial carries its own
seed, so the results are the same whatever the engine, the worker count or the order runs finish
in. --cluster tcp://HOST:PORT sends the runs to a Dask scheduler. Rerun with the same --out to
resume an interrupted campaign: finished runs are kept, not rerun.
"""
import argparse
import csv
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Dict, List, Optional, Set, Tuple, Union

import numpy as np
import yaml

from caves_analysis.metrics import MetricParams, metrics_of
from caves_common.config import parse_config
from caves_common.validation import ConfigError, load_yaml
from caves_experiments.inprocess import run_data_of
from caves_experiments.runner import ROOT, RunError, run
from caves_sim import closed_loop
from caves_sim.scenario import load_scenario, parse_scenario
from caves_sim.sim_config import load_sim_config

# label -> (controller, recovery on): VET as shipped, the paper's VET, the paper's baseline
# a campaign's labels: (controller, recovery on)
LABELS = {"vet": ("vet", True), "vet_paper": ("vet", False), "baseline": ("baseline", False)}
COLOURS = {"vet": "tab:blue", "vet_paper": "tab:green", "baseline": "tab:red"}
ENGINES = ("inprocess", "ros")
VET_CONFIG = ROOT / "config" / "vet.yaml"
SIM_CONFIG = ROOT / "config" / "sim.yaml"
FORCE_RANGE_N = (5.0, 25.0)
FIELDS = ("trial", "controller", "force_n", "direction_rad", "time_s", "dropout_s", "seed",
          "formation_broken", "max_projected_distance_m", "recovery_time_s", "status")


def variants(base: Dict, trials: int, seed: int) -> List[Dict]:
    """The randomised scenarios (as YAML trees), the same for a given base, count and seed."""
    rng = np.random.default_rng(seed)
    out = []
    duration = float(base["duration"])
    for i in range(trials):
        force = float(rng.uniform(*FORCE_RANGE_N))
        direction = float(rng.uniform(-math.pi, math.pi))
        start = float(rng.uniform(0.2, 0.4) * duration)
        tree = dict(base, name="%s_trial%03d" % (base["name"], i),
                    seed=int(rng.integers(0, 2 ** 31)))
        tree["perturbations"] = [{"robot": "auv", "when": {"time": round(start, 3)},
                                  "force": [round(force * math.cos(direction), 3),
                                            round(force * math.sin(direction), 3), 0.0],
                                  "duration": 2.0}]
        dropout = float(rng.uniform(1.0, 5.0)) if rng.random() < 0.5 else 0.0
        tree["dropouts"] = ([{"camera": "auv",
                              "start": round(float(rng.uniform(0.1, 0.6) * duration), 3),
                              "duration": round(dropout, 3)}] if dropout else [])
        parse_scenario(tree)                      # every variant is a valid scenario
        out.append(tree)
    return out


def vet_tree(label: str) -> Dict:
    """config/vet.yaml's tree with the label's recovery switch."""
    tree = load_yaml(str(VET_CONFIG), "VET configuration")
    tree["recovery"]["enabled"] = LABELS[label][1]
    return tree


def vet_config_for(label: str, out: Path) -> Path:
    """vet_tree(label) written into ``out`` (for the ros engine's nodes)."""
    tree = vet_tree(label)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "vet.yaml"
    path.write_text(yaml.safe_dump(tree, sort_keys=False))
    return path


def inprocess_metrics(scenario_file: Union[Path, Dict], label: str) -> Dict:
    """One run in this process (caves_sim.closed_loop), judged by the bag's metrics code; the
    scenario as a file or as its tree (what a cluster's worker is sent)."""
    tree = vet_tree(label)
    scenario = parse_scenario(scenario_file) if isinstance(scenario_file, dict) \
        else load_scenario(str(scenario_file))
    config = parse_config(tree)
    trace = closed_loop.run(config, load_sim_config(str(SIM_CONFIG)), scenario, LABELS[label][0])
    return metrics_of(run_data_of(trace), MetricParams.of(config, scenario.break_distance_m))


def _run_one(path: Union[Path, Dict], label: str, out: Path, engine: str = "inprocess") -> Dict:
    try:
        if engine == "inprocess":
            m = inprocess_metrics(path, label)
        else:
            assert isinstance(path, Path), "the ros engine runs scenario files"
            m = run(path, LABELS[label][0], out, vet_config=vet_config_for(label, out))
        return {"formation_broken": m["formation_broken"],
                "max_projected_distance_m": round(m["max_projected_distance_m"], 4),
                "recovery_time_s": m["recovery_time_s"], "status": "ok"}
    except (RunError, ConfigError, ValueError) as error:
        return {"formation_broken": "", "max_projected_distance_m": "", "recovery_time_s": "",
                "status": "failed: %s" % error}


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


MANIFEST = "campaign.json"   # what a campaign directory holds: resumed only for the same one


def _typed(row: Dict) -> Dict:
    """A campaign.csv row read back with the types the runs gave it."""
    out = dict(row)
    for key in ("trial", "seed"):
        out[key] = int(row[key])
    for key in ("force_n", "direction_rad", "time_s", "dropout_s"):
        out[key] = float(row[key])
    if row["status"] == "ok":
        out["formation_broken"] = row["formation_broken"] == "True"
        out["max_projected_distance_m"] = float(row["max_projected_distance_m"])
        out["recovery_time_s"] = float(row["recovery_time_s"]) if row["recovery_time_s"] else None
    return out


def _resume(out: Path, manifest: Dict) -> List[Dict]:
    """The finished runs of the same campaign already in ``out`` (none for a new directory); a
    directory holding another campaign is refused rather than mixed."""
    path, csv_path = out / MANIFEST, out / "campaign.csv"
    if path.exists():
        if json.loads(path.read_text()) != manifest:
            raise ConfigError("%s holds another campaign (scenario or seed differ): choose "
                              "another --out" % out)
        if csv_path.exists():
            with open(csv_path, newline="") as stream:
                return [_typed(r) for r in csv.DictReader(stream) if r["status"] == "ok"]
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return []


class _Pool:
    """Where runs go: a local process pool, or a Dask cluster's scheduler (in-process runs only:
    the scenario is sent as its tree, so workers need the same checkout, not the same disk)."""

    def __init__(self, jobs: int, cluster: Optional[str]) -> None:
        self.client = None
        if cluster:
            from distributed import Client
            self.client = Client(cluster, timeout=30)
            self.client.wait_for_workers(1, timeout=120)
            self.executor = self.client.get_executor(pure=False)
        else:
            self.executor = ProcessPoolExecutor(max_workers=jobs)

    def close(self) -> None:
        self.executor.shutdown(wait=True)
        if self.client is not None:
            self.client.close()


def run_campaign(scenario: Path, trials: int, jobs: int, out: Path, seed: int = 1,
                 engine: str = "inprocess", cluster: Optional[str] = None
                 ) -> Tuple[List[Dict], Dict[str, Dict]]:
    """The campaign's rows and summary; writes campaign.csv (row by row as runs finish, so an
    interrupted campaign resumes from it without rerunning finished runs), summary.json and
    survival.png to ``out`` and prints progress. A bad scenario is a ConfigError."""
    if cluster and engine != "inprocess":
        raise ConfigError("--cluster runs the in-process engine only (ros runs need a roscore "
                          "and shared storage per worker)")
    base = load_yaml(str(scenario), "scenario")
    parse_scenario(base)
    trees = variants(base, trials, seed)
    rows = [r for r in _resume(out, {"scenario": base, "seed": seed}) if r["trial"] < trials]
    done: Set[Tuple[int, str]] = {(r["trial"], r["controller"]) for r in rows}
    if done:
        print("resuming: %d of %d runs already in %s" % (len(done), trials * len(LABELS),
                                                         out / "campaign.csv"), flush=True)
    csv_path = out / "campaign.csv"
    with open(csv_path, "w", newline="") as stream:        # the finished rows, then the new ones
        writer = csv.DictWriter(stream, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    pool = _Pool(jobs, cluster)
    jobs_of = {}
    started = time.monotonic()
    try:
        for i, tree in enumerate(trees):
            trial_dir = out / "trials" / ("trial_%03d" % i)
            trial_dir.mkdir(parents=True, exist_ok=True)
            path = trial_dir / "scenario.yaml"
            path.write_text(yaml.safe_dump(tree, sort_keys=False))
            p = tree["perturbations"][0]
            meta = {"trial": i, "force_n": round(math.hypot(*p["force"][:2]), 3),
                    "direction_rad": round(math.atan2(p["force"][1], p["force"][0]), 3),
                    "time_s": p["when"]["time"],
                    "dropout_s": tree["dropouts"][0]["duration"] if tree["dropouts"] else 0.0,
                    "seed": tree["seed"]}
            for controller in LABELS:
                if (i, controller) in done:
                    continue
                future = pool.executor.submit(_run_one, tree if cluster else path, controller,
                                              trial_dir / controller, engine)
                jobs_of[future] = dict(meta, controller=controller)
        with open(csv_path, "a", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=FIELDS)
            for n, future in enumerate(as_completed(jobs_of), start=1):
                row = dict(jobs_of[future], **future.result())
                rows.append(row)
                writer.writerow(row)
                stream.flush()
                elapsed = time.monotonic() - started
                print("[%d/%d] trial %d %s: %s (ETA %.0f s)" % (
                    n, len(jobs_of), row["trial"], row["controller"],
                    row["status"] if row["status"] != "ok" else
                    ("broken" if row["formation_broken"] else "kept"),
                    elapsed / n * (len(jobs_of) - n)), flush=True)
    finally:
        pool.close()
    rows.sort(key=lambda r: (r["trial"], list(LABELS).index(r["controller"])))
    with open(csv_path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    survival_plot(rows, out / "survival.png")
    result = summary(rows)
    (out / "summary.json").write_text(json.dumps(result, indent=2) + "\n")
    return rows, result


def parser() -> argparse.ArgumentParser:
    cli = argparse.ArgumentParser(prog="caves campaign", description=__doc__.splitlines()[2])
    cli.add_argument("scenario", type=Path)
    cli.add_argument("--trials", type=int, required=True)
    cli.add_argument("--jobs", type=int, default=1)
    cli.add_argument("--out", type=Path, required=True)
    cli.add_argument("--seed", type=int, default=1)
    cli.add_argument("--engine", choices=ENGINES, default="inprocess",
                     help="inprocess: the pure loop (fast); ros: full ROS runs with bags")
    cli.add_argument("--cluster", metavar="tcp://HOST:PORT",
                     help="a running Dask scheduler (docs/campaigns.md); default: local processes")
    return cli


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if args.trials < 1 or args.jobs < 1:
        print("caves campaign: --trials and --jobs must be >= 1", file=sys.stderr)
        return 2
    try:
        rows, result = run_campaign(args.scenario, args.trials, args.jobs, args.out, args.seed,
                                    args.engine, args.cluster)
    except (ConfigError, OSError) as error:
        print("caves campaign: %s" % error, file=sys.stderr)
        return 1
    print("\n".join(summary_lines(result)))
    failed = [r for r in rows if r["status"] != "ok"]
    for r in failed:
        print("FAILED trial %d %s: %s" % (r["trial"], r["controller"], r["status"]))
    print("%s, %s" % (args.out / "campaign.csv", args.out / "survival.png"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
