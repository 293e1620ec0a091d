#!/usr/bin/env python3
"""make bench, murky water: the robots' detector (config/detector.yaml) beside libapriltag at its
stock settings, detection rate and CPU per frame against the water's optical depth c r:
  - rendered: each robot's camera filming the other's tag (caves_sim.detection_curve; one
    seed's 60 frames a depth for both detectors alike, the shipped curve five seeds' 300);
  - photographs: the repository's photographs through the same water (caves_sim.photographs),
    a still 10-frame video of each of 24 crops;
the render campaigns' engine: exp2 in process with rendered cameras, real-time factor per core,
in each water preset, and a run in which the formation breaks (trial 5 of the seed-11 campaign,
the baseline: the robots lose each other from view for most of it), as the engine runs it and
with every frame searched whole; and a lost detector (the robots' cost): each camera filming
`murky_pond` with the partner out of view, every frame searched whole, CPU per frame over the
first low_contrast_frames (every stage) and after them (the stages in turn, and every stage for
comparison). Writes the JSON given as argument; prints a summary."""
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Dict

if TYPE_CHECKING:
    from caves_common.config import VetConfig
    from caves_sim.sim_config import SimConfig
    from caves_sim.water import Water

ROOT = Path(__file__).resolve().parents[1]
TRANSMISSIONS = (0.3, 0.2, 0.1, 0.05, 0.03, 0.02)
LOST_FRAMES = 48   # searched whole after the first low_contrast_frames


def lost_frame_ms(vet: "VetConfig", sim: "SimConfig", params: Dict[str, str],
                  water: "Water") -> Dict[str, Dict[str, float]]:
    """Each robot's camera in ``water``, the partner out of view (the background only): ms of
    detector CPU per frame over the first low_contrast_frames frames and over LOST_FRAMES more,
    with the stages in turn (low_contrast_spread) and with every stage every frame."""
    from caves_common.config import VIEWS
    from caves_sim.cameras import Camera
    from caves_sim.detection_curve import U_POSE
    from caves_sim.render import Renderer
    from caves_vision.detector import Detector
    first = int(params["low_contrast_frames"])
    out = {}
    for robot, other in VIEWS:
        camera = Camera(vet, sim.cameras, robot, [])
        s_pose = (0.1, 0.0, 0.0, 0.0, 0.0, 0.0)
        view = camera.view(U_POSE, s_pose) if robot == "auv" else camera.view(s_pose, U_POSE)
        view = dataclasses.replace(view, corners=None)
        renderer = Renderer(camera, sim, water, 1)
        images = [renderer.render(view, False) for _ in range(first + LOST_FRAMES)]
        row = {}
        for label, spread in (("in_turn", "true"), ("every_stage", "false")):
            reader = Detector(dict(params, id_whitelist=str(vet.robot(other).tag_id),
                                   low_contrast_spread=spread))
            cpu = []
            for image in images:
                start = time.process_time()
                if reader.detect(image):
                    raise RuntimeError("bench: a tag found in a tag-free %s frame" % robot)
                cpu.append(time.process_time() - start)
            if spread == "true":
                row["first_%d_ms" % first] = 1e3 * sum(cpu[:first]) / first
            row["after_ms_" + label] = 1e3 * sum(cpu[first:]) / LOST_FRAMES
        out[robot] = row
    return out


def broken_run(vet: "VetConfig", sim: "SimConfig", params: Dict[str, str]) -> Dict[str, float]:
    """Trial 5 of the seed-11 rendered murky_pond campaign with the baseline (the formation
    breaks): CPU as the engine runs it, and with every frame searched whole (the same trace)."""
    from caves_common.validation import load_yaml
    from caves_experiments.campaign import variants
    from caves_sim.closed_loop import run
    from caves_sim.scenario import parse_scenario
    base = load_yaml(str(ROOT / "config" / "scenarios" / "exp2_perturbation.yaml"))
    scenario = parse_scenario(variants(dict(base, camera_mode="render"), 40, 11)[5])
    cpu, commands = [], []
    for search_out_of_view in (False, True):
        start = time.process_time()
        trace = run(vet, sim, scenario, "baseline", "render", sim.water("murky_pond"), params,
                    search_out_of_view)
        cpu.append(time.process_time() - start)
        commands.append(trace.commands)
    if commands[0] != commands[1]:
        raise RuntimeError("bench: the broken run differs when every frame is searched whole")
    return {"sim_s": scenario.duration, "cpu_s": cpu[0],
            "real_time_factor_per_core": scenario.duration / cpu[0],
            "searched_whole_cpu_s": cpu[1], "searched_whole_factor": scenario.duration / cpu[1]}


def main(out: str) -> int:
    import math

    from caves_common.config import load_config
    from caves_sim import detection_curve, photographs
    from caves_sim.closed_loop import run
    from caves_sim.scenario import load_scenario
    from caves_sim.sim_config import load_sim_config
    from caves_vision.detector import Detector, load_params, stock
    vet = load_config(str(ROOT / "config" / "vet.yaml"))
    sim = load_sim_config(str(ROOT / "config" / "sim.yaml"))
    ours = load_params(str(ROOT / "config" / "detector.yaml"))
    stock_params = stock(ours)
    result = {"rendered": {}, "photographs": {}, "render_engine": {}}
    for name, params in (("ours", ours), ("stock libapriltag", stock_params)):
        for robot, points in detection_curve.curves(vet, sim, params, 60, (1,)).items():
            result["rendered"]["%s/%s" % (name, robot)] = [dataclasses.asdict(p) for p in points]
        shots = photographs.shots(ROOT / "tests" / "data" / "apriltag-upstream", alone=True)[::2]
        rows = []
        for t in TRANSMISSIONS:
            found = frames = 0
            cpu = 0.0
            for i, shot in enumerate(shots):
                detector = Detector(dict(params, id_whitelist="0"))
                for image in photographs.murky_video(shot, t, sim.cameras.render, i, 10):
                    start = time.process_time()
                    seen = detector.detect(image)
                    cpu += time.process_time() - start
                    found += photographs.found(shot.tags[0], [(f.id, f.corners) for f in seen],
                                               4.0)
                    frames += 1
            rows.append({"transmission": t, "depth": -math.log(t), "rate": found / frames,
                         "cpu_ms": 1e3 * cpu / frames})
        result["photographs"][name] = rows
    scenario = load_scenario(str(ROOT / "config" / "scenarios" / "exp2_perturbation.yaml"))
    for water in ("tank", "murky_pond"):
        start = time.process_time()
        trace = run(vet, sim, scenario, "vet", "render", sim.water(water), ours)
        cpu = time.process_time() - start
        result["render_engine"][water] = {"sim_s": scenario.duration, "cpu_s": cpu,
                                          "real_time_factor_per_core": scenario.duration / cpu,
                                          "frames": len(trace.time)}
    result["render_engine"]["murky_pond, a run that breaks"] = broken_run(vet, sim, ours)
    result["lost_frame_murky_pond"] = lost_frame_ms(vet, sim, ours, sim.water("murky_pond"))
    Path(out).write_text(json.dumps(result, indent=2) + "\n")
    for key, rows in result["photographs"].items():
        print("photographs %-18s %s" % (key, "  ".join("T %.2f: %.2f (%.1f ms)" % (
            r["transmission"], r["rate"], r["cpu_ms"]) for r in rows)))
    for key, points in result["rendered"].items():
        print("rendered %-22s %s" % (key, "  ".join("%.2f: %.2f (%.1f ms)" % (
            p["depth"], p["rate"], p["cpu_ms"]) for p in points)))
    for water, r in result["render_engine"].items():
        print("render engine, exp2 in %s: %.1fx real time per core%s" % (
            water, r["real_time_factor_per_core"], "" if "searched_whole_factor" not in r else
            " (every frame searched whole: %.1fx)" % r["searched_whole_factor"]))
    for robot, r in result["lost_frame_murky_pond"].items():
        print("lost in murky_pond, %s's camera: %s" % (robot, "  ".join(
            "%s %.1f ms" % (k, v) for k, v in r.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
