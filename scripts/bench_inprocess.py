#!/usr/bin/env python3
"""make bench: the in-process loop's real-time factor per core (caves_sim.closed_loop, the
campaigns' default engine), exp2 and exp3 with VET: simulated seconds per CPU second.
Usage: bench_inprocess.py OUT.json"""
import json
import sys
import time
from pathlib import Path

from caves_common.config import load_config
from caves_sim.closed_loop import run
from caves_sim.scenario import load_scenario
from caves_sim.sim_config import load_sim_config

ROOT = Path(__file__).resolve().parents[1]


def main(out: str) -> None:
    vet = load_config(str(ROOT / "config" / "vet.yaml"))
    sim = load_sim_config(str(ROOT / "config" / "sim.yaml"))
    results = []
    for name in ("exp2_perturbation", "exp3_lawnmower"):
        scenario = load_scenario(str(ROOT / "config" / "scenarios" / (name + ".yaml")))
        cpu, wall = time.process_time(), time.monotonic()
        trace = run(vet, sim, scenario, "vet")
        cpu, wall = time.process_time() - cpu, time.monotonic() - wall
        simulated = len(trace.time) / sim.camera_rate_hz
        results.append({"scenario": name, "sim_time_s": simulated, "cpu_s": cpu, "wall_s": wall,
                        "real_time_factor_per_core": simulated / cpu,
                        "cpu_ms_per_frame": 1e3 * cpu / len(trace.time)})
        print("%s: %.0f s simulated in %.2f s of CPU: %.1fx real time per core"
              % (name, simulated, cpu, simulated / cpu))
    Path(out).write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main(sys.argv[1])
