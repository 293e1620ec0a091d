"""./caves campaign SCENARIO.yaml --trials N --jobs J --out DIR [--seed S] [--engine E]
                   [--cluster A] [--camera-mode render] [--water PRESET]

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
resume an interrupted campaign: finished runs are kept, not rerun. --camera-mode render
--water PRESET: every frame rendered through that water and read by the robots' detector (the
C++ core, in process; docs/simulation.md).
"""
import argparse
import csv
import json
import math
import multiprocessing
import os
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Dict, List, Optional, Set, Tuple, Union

import numpy as np
import yaml

from caves_analysis.metrics import MetricParams, metrics_of
from caves_common.config import parse_config
from caves_common.files import write_atomically
from caves_common.paths import config_file
from caves_common.validation import ConfigError, load_yaml
from caves_experiments.campaign_rows import FIELDS, FORCE_RANGE_N, LABELS, csv_text, resume
from caves_experiments.campaign_stats import summary, summary_lines, survival_plot
from caves_experiments.inprocess import run_data_of
from caves_experiments.runner import (
    RunError,
    Terminated,
    exclusive,
    prepare_out,
    run,
    stopped_by,
    terminating_signals,
)
from caves_sim import closed_loop
from caves_sim.scenario import load_scenario, parse_scenario
from caves_sim.sim_config import load_sim_config
from caves_sim.water_reach import warn_of_water
from caves_vision.detector import load_params

ENGINES = ("inprocess", "ros")
VET_CONFIG = config_file("vet.yaml")
SIM_CONFIG = config_file("sim.yaml")
DETECTOR_CONFIG = config_file("detector.yaml")
# Local workers: never more than the runs to do, nor than this many per core (a ros run is a
# roscore and nine nodes; more at once only slows every one of them).
JOBS_PER_CORE = 4
MAX_TRIALS = 100_000   # 300,000 runs: beyond any campaign's need, bounded all the same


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
    sim = load_sim_config(str(SIM_CONFIG))
    render = scenario.camera_mode == "render"
    trace = closed_loop.run(config, sim, scenario, LABELS[label][0], scenario.camera_mode,
                            sim.water(scenario.water),
                            load_params(str(DETECTOR_CONFIG)) if render else None)
    return metrics_of(run_data_of(trace), MetricParams.of(config, scenario.break_distance_m))


_running = False   # in a local worker: a run is under way (what SIGTERM must stop first)


def _run_one(path: Union[Path, Dict], label: str, out: Path, engine: str = "inprocess") -> Dict:
    global _running
    _running = True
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
    except Terminated as stop:          # the run has stopped what it started: leave quietly
        os._exit(128 + stop.signum)
    finally:
        _running = False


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
            self.executor = ProcessPoolExecutor(max_workers=jobs, initializer=_worker_started)

    def close(self, cancel: bool = False) -> None:
        """With cancel (a signal, Ctrl-C): no new run starts, and each local worker is sent
        SIGTERM, on which its run stops what it started (caves_experiments.runner)."""
        if cancel:
            self.executor.shutdown(wait=False, cancel_futures=True)
            workers = multiprocessing.active_children()
            for worker in workers:
                worker.terminate()
            for worker in workers:
                worker.join(30.0)
                if worker.is_alive():
                    worker.kill()
        self.executor.shutdown(wait=True)
        if self.client is not None:
            self.client.close()


def _worker_started() -> None:
    """A local worker: SIGTERM stops its run cleanly (as it does ./caves run's), and Ctrl-C at
    the terminal is left to the campaign, which then stops the workers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _terminated)


def _terminated(signum: int, _frame) -> None:
    """A worker's SIGTERM: a run under way stops what it started (Terminated unwinds it); an
    idle worker just leaves."""
    if _running:
        raise Terminated(signum)
    os._exit(128 + signum)


def local_jobs(jobs: int, runs: int) -> int:
    """The local workers for ``runs`` runs when ``jobs`` were asked: at most JOBS_PER_CORE per
    core and never more than the runs (1,000 asked for 3 runs used to fork 1,000 workers)."""
    return max(1, min(jobs, runs, JOBS_PER_CORE * (os.cpu_count() or 1)))


def run_campaign(scenario: Path, trials: int, jobs: int, out: Path, seed: int = 1,
                 engine: str = "inprocess", cluster: Optional[str] = None,
                 camera_mode: str = "", water: Union[str, Dict[str, float]] = ""
                 ) -> Tuple[List[Dict], Dict[str, Dict]]:
    """The campaign's rows and summary; writes campaign.csv (row by row as runs finish, so an
    interrupted campaign resumes from it without rerunning finished runs), summary.json and
    survival.png to ``out`` and prints progress. A bad scenario is a ConfigError.
    ``camera_mode``, ``water`` (a preset's name or a water's mapping, caves_sim.water): set in
    every variant ('' = the scenario's)."""
    if cluster and engine != "inprocess":
        raise ConfigError("--cluster runs the in-process engine only (ros runs need a roscore "
                          "and shared storage per worker)")
    base = load_yaml(str(scenario), "scenario")
    if camera_mode:
        base["camera_mode"] = camera_mode
    if water:
        base["water"] = water
    sim = load_sim_config(str(SIM_CONFIG))
    warn_of_water(parse_config(vet_tree("vet")), sim, sim.water(parse_scenario(base).water))
    with exclusive(prepare_out(out)):
        return _locked_campaign(base, trials, jobs, out, seed, engine, cluster)


def _locked_campaign(base: Dict, trials: int, jobs: int, out: Path, seed: int, engine: str,
                     cluster: Optional[str]) -> Tuple[List[Dict], Dict[str, Dict]]:
    """run_campaign() once it holds out/.lock (two campaigns on one directory would mix)."""
    trees = variants(base, trials, seed)
    rows = resume(out, {"scenario": base, "seed": seed}, trees)
    done: Set[Tuple[int, str]] = {(r["trial"], r["controller"]) for r in rows}
    if done:
        print("resuming: %d of %d runs already in %s" % (len(done), trials * len(LABELS),
                                                         out / "campaign.csv"), flush=True)
    csv_path = out / "campaign.csv"
    write_atomically(csv_path, csv_text(rows))              # the finished rows, then the new ones
    to_run = trials * len(LABELS) - len(done)
    workers = jobs if cluster else local_jobs(jobs, to_run)
    if workers < jobs:
        print("--jobs %d: %d local worker%s (%d run%s to do, at most %d per core)" % (
            jobs, workers, "" if workers == 1 else "s", to_run, "" if to_run == 1 else "s",
            JOBS_PER_CORE), flush=True)
    pool = _Pool(workers, cluster)
    jobs_of = {}
    started = time.monotonic()
    cancelled = True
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
        cancelled = False
    finally:
        pool.close(cancel=cancelled)
    rows.sort(key=lambda r: (r["trial"], list(LABELS).index(r["controller"])))
    write_atomically(csv_path, csv_text(rows))
    survival_plot(rows, out / "survival.png")
    result = summary(rows)
    write_atomically(out / "summary.json", json.dumps(result, indent=2) + "\n")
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
    cli.add_argument("--camera-mode", choices=("geometric", "render"), default="",
                     help="override the scenario's: render draws each frame through the water "
                          "and runs the robots' detector on it")
    cli.add_argument("--water", default="", metavar="PRESET",
                     help="a water preset of config/sim.yaml (tank, clear_pond, murky_pond, "
                          "very_murky); default: the scenario's")
    return cli


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if not 1 <= args.trials <= MAX_TRIALS or args.jobs < 1:
        print("caves campaign: --trials must be in [1, %d] and --jobs >= 1" % MAX_TRIALS,
              file=sys.stderr)
        return 2
    try:
        with terminating_signals():
            rows, result = run_campaign(args.scenario, args.trials, args.jobs, args.out,
                                        args.seed, args.engine, args.cluster, args.camera_mode,
                                        args.water)
    except (ConfigError, OSError, RunError) as error:
        print("caves campaign: %s" % error, file=sys.stderr)
        return 1
    except KeyboardInterrupt as stop:
        signum = stopped_by(stop)
        print("caves campaign: stopped by %s; its workers were stopped, the finished runs are "
              "in %s (rerun to resume)" % (signal.Signals(signum).name,
                                           args.out / "campaign.csv"), file=sys.stderr)
        return 128 + signum
    print("\n".join(summary_lines(result)))
    failed = [r for r in rows if r["status"] != "ok"]
    for r in failed:
        print("FAILED trial %d %s: %s" % (r["trial"], r["controller"], r["status"]))
    print("%s, %s" % (args.out / "campaign.csv", args.out / "survival.png"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
