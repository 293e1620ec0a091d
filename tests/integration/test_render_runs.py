"""Runs with rendered cameras through the real detector nodelets (`./caves run --camera-mode
render`), in clear and in murky water, judged from the bag and against the in-process render
engine."""
import numpy as np
from test_scenarios import SCENARIOS, caves_run, final_positions

from caves_analysis.bagio import read_topics

from conftest import ROOT


def test_render_mode_through_the_real_detector_nodelet(tmp_path):
    m = caves_run(tmp_path, "exp1_nominal", "vet", "--camera-mode", "render")
    assert m["camera_mode"] == "render" and m["unanswered_frames"] == 0
    assert m["mission_completed"] and m["max_projected_distance_m"] < 0.2
    s = read_topics(tmp_path / "run.bag", ["/bluerov/tag_detections", "/mallard/tag_detections"])
    for topic, series in s.items():
        seen = [d for msg in series.messages for d in msg.detections]
        assert len(seen) > 0.9 * len(series.messages), topic
        # libapriltag's own measure: the geometric cameras leave it at 0
        assert min(d.decision_margin for d in seen) > 15.0, topic


def test_murky_water_through_the_nodelets_is_the_in_process_render_engine(tmp_path):
    """exp2 in murky_pond (c 3/m) with rendered cameras through both detector nodelets: the
    formation is kept, both cameras track the other's tag through the water, and the run is the
    render campaigns' engine's (the same renderer and the same C++ core, in process)."""
    from caves_common.config import load_config
    from caves_sim.closed_loop import run
    from caves_sim.scenario import load_scenario
    from caves_sim.sim_config import load_sim_config
    from caves_vision.detector import load_params
    m = caves_run(tmp_path, "exp2_perturbation", "vet", "--camera-mode", "render", "--water",
                  "murky_pond")
    assert m["water"] == "murky_pond" and m["unanswered_frames"] == 0
    assert not m["formation_broken"] and m["los_lost_s"]["asv"] < 1.0
    s = read_topics(tmp_path / "run.bag", ["/bluerov/tag_detections", "/mallard/tag_detections"])
    for topic, series in s.items():
        seen = sum(1 for msg in series.messages if msg.detections)
        assert seen > 0.8 * len(series.messages), topic
    sim = load_sim_config(str(ROOT / "config" / "sim.yaml"))
    trace = run(load_config(str(ROOT / "config" / "vet.yaml")), sim,
                load_scenario(str(SCENARIOS / "exp2_perturbation.yaml")), "vet", "render",
                sim.water("murky_pond"), load_params(str(ROOT / "config" / "detector.yaml")))
    auv, asv = final_positions(tmp_path / "run.bag")
    assert np.allclose(np.array(trace.auv)[:, :3], auv, rtol=0.0, atol=1e-6)
    assert np.allclose(np.array(trace.asv)[:, :3], asv, rtol=0.0, atol=1e-6)
