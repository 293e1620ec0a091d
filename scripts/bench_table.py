#!/usr/bin/env python3
"""Prints the markdown tables of out/bench/*.json (docs/vision.md quotes them)."""
import json
import sys
from pathlib import Path


def main(directory: str) -> None:
    root = Path(directory)
    core = json.loads((root / "detector_core.json").read_text())
    print("Detector core, ms per frame (bench_detector)\n")
    print("| sequence | mode | decimate | threads | min white-black | median ms | p99 ms | CPU ms "
          "| core share at 30 Hz | recall |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in core["results"]:
        print("| %s | %s | %g | %d | %d | %.2f | %.2f | %.2f | %.3f | %.2f |" % (
            r["sequence"], r["mode"], r["decimate"], r["threads"], r["min_white_black_diff"],
            r["median_ms"], r["p99_ms"],
            r["cpu_ms_per_frame"], r["core_share_at_30hz"], r["recall"]))
    print("\nTagDetector nodelet from outside (../shared/bench/detector_bench.py, 900 frames at "
          "30 Hz)\n")
    print("| config | recall | latency p50 ms | latency p99 ms | CPU ms/frame | peak RSS MB |")
    print("|---|---|---|---|---|---|")
    for path in sorted(root.glob("caves_nodelet_*.json")):
        r = json.loads(path.read_text())
        print("| %s | %.3f | %.1f | %.1f | %.2f | %.0f |" % (
            r["label"], r["recall"], r["latency_ms"]["median"], r["latency_ms"]["p99"],
            r["cpu_s_per_frame"] * 1e3, r["peak_rss_mb"]))


    print("\nSimulation, exp3_lawnmower with VET (./caves run, the median of three runs)\n")
    print("| camera mode | simulated s | physics loop wall s | real-time factor | the three runs "
          "| whole run wall s |")
    print("|---|---|---|---|---|---|")
    for mode in ("geometric", "render"):
        path = root / ("sim_%s.json" % mode)
        if path.exists():
            r = json.loads(path.read_text())
            runs = ", ".join("%.1fx" % f for f in r.get("real_time_factors",
                                                        [r["real_time_factor"]]))
            print("| %s | %.0f | %.1f | %.1fx | %s | %.1f |" % (
                mode, r["sim_time_s"], r["wall_time_s"], r["real_time_factor"], runs,
                r["run_wall_time_s"]))
    path = root / "inprocess.json"
    if path.exists():
        print("\nIn-process loop (caves_sim.closed_loop, the campaigns' engine), VET\n")
        print("| scenario | simulated s | CPU s | real-time factor per core | CPU ms per frame |")
        print("|---|---|---|---|---|")
        for r in json.loads(path.read_text()):
            print("| %s | %.0f | %.2f | %.1fx | %.2f |" % (
                r["scenario"], r["sim_time_s"], r["cpu_s"], r["real_time_factor_per_core"],
                r["cpu_ms_per_frame"]))
    path = root / "bridge.json"
    if path.exists():
        r = json.loads(path.read_text())
        print("\nPX4 bridge, cmd_vel at 23 Hz to a fake PX4 over UDP (scripts/bench_bridge.py)\n")
        print("| latency p50 ms | p95 ms | max ms | setpoints Hz | interval std ms | max ms "
              "| bridge CPU % |")
        print("|---|---|---|---|---|---|---|")
        print("| %.1f | %.1f | %.1f | %.2f | %.2f | %.1f | %.1f |" % (
            r["latency_ms"]["median"], r["latency_ms"]["p95"], r["latency_ms"]["max"],
            r["setpoint_rate_hz"], r["setpoint_interval_ms"]["std"],
            r["setpoint_interval_ms"]["max"],
            r["bridge_cpu_percent"]))
        f = r.get("flood")
        if f:
            print("\nunder a flood of %.0f datagrams/s with the FCU's ids from another address: "
                  "bridge CPU %.1f %%, %.1f setpoints/s still reaching the FCU"
                  % (f["datagrams_per_s"], f["bridge_cpu_percent"],
                     f["setpoints_to_the_fcu_per_s"]))
    path = root / "water.json"
    if path.exists():
        water(json.loads(path.read_text()))


def _rate_table(lead: str, series: dict, first) -> None:
    """One row per point: ``first(point)`` then each series' "rate (CPU ms)"."""
    names = list(series)
    print("| %s | %s |" % (lead, " | ".join(names)))
    print("|%s" % ("---|" * (lead.count("|") + 1 + len(names))))
    for i, point in enumerate(series[names[0]]):
        print("| %s | %s |" % (first(point), " | ".join(
            "%.2f (%.1f)" % (series[n][i]["rate"], series[n][i]["cpu_ms"]) for n in names)))


def water(r: dict) -> None:
    """Murky water: detection rate (CPU ms per frame) against c r, ours beside stock."""
    print("\nMurky water, photographs through the render mode's water (scripts/bench_water.py): "
          "detection rate (CPU ms per frame)\n")
    _rate_table("transmission | c r", r["photographs"],
                lambda p: "%.2f | %.2f" % (p["transmission"], p["depth"]))
    print("\nRendered: each camera filming the other robot's tag, detection rate (CPU ms per "
          "frame)\n")
    _rate_table("c r", r["rendered"], lambda p: "%.2f" % p["depth"])
    print("\nRender campaigns' engine (exp2 in process, rendered cameras, the C++ detector): "
          + ", ".join("%s %.1fx real time per core" % (w, e["real_time_factor_per_core"])
                      for w, e in r["render_engine"].items()))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/bench")
