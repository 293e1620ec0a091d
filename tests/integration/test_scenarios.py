"""The paper's experiments run as users run them (`./caves run`: own roscore on a free port, the
physics node and both robot stacks, a bag), judged from the recorded bag."""
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from caves_analysis.bagio import read_topics, record_times

from conftest import ROOT, busy_processes, stop_busy

SCENARIOS = ROOT / "config" / "scenarios"
# the tests sharing runs (eight runs) run in one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group(__name__)


def caves_run(out: Path, scenario, controller: str, *extra: str) -> dict:
    """scenario: a shipped scenario's name, or a file."""
    path = scenario if isinstance(scenario, Path) else SCENARIOS / (scenario + ".yaml")
    result = subprocess.run([str(ROOT / "caves"), "run", str(path),
                             "--controller", controller, "--out", str(out), *extra],
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stdout + result.stderr
    assert (out / "run.bag").exists()
    return json.loads((out / "metrics.json").read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    cases = [("exp1_nominal", "vet"), ("exp2_perturbation", "vet"),
             ("exp2_perturbation", "baseline"),
             ("exp3_lawnmower", "vet"), ("dropout", "vet"), ("dropout", "baseline"),
             ("exp2_sideways", "vet"), ("exp2_sideways", "baseline")]
    out = {}
    for scenario, controller in cases:
        d = tmp_path_factory.mktemp("%s_%s" % (scenario, controller))
        out[scenario, controller] = (d, caves_run(d, scenario, controller))
    return out


def final_positions(bag: Path):
    s = read_topics(bag, ["/sim/auv/ground_truth", "/sim/asv/ground_truth"])
    return [np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z]
                      for m in s[t].messages])
            for t in ("/sim/auv/ground_truth", "/sim/asv/ground_truth")]


def test_every_frame_was_answered_and_the_bag_is_complete(runs):
    for (scenario, controller), (d, m) in runs.items():
        assert m["unanswered_frames"] == 0, (scenario, controller)
        assert m["sim_time_s"] == pytest.approx({"exp1_nominal": 40, "exp2_perturbation": 60,
                                                 "exp3_lawnmower": 240, "dropout": 60,
                                                 "exp2_sideways": 60}[scenario],
                                                abs=0.1)
        assert m["real_time_factor"] > 1.0


def test_exp1_both_robots_converge_and_settle(runs):
    d, m = runs["exp1_nominal", "vet"]
    auv, asv = final_positions(d / "run.bag")
    assert asv[-1][:2] == pytest.approx([1.0, 1.0], abs=0.05)
    assert auv[-1][:2] == pytest.approx([1.0, 1.0], abs=0.05)
    assert m["mission_completed"] and not m["formation_broken"]
    assert m["settling_time_s"] < 35.0   # the paper: by 20 s; ours about 30 (docs/simulation.md)
    tether = read_topics(d / "run.bag", ["/bluerov/tether_state"])["/bluerov/tether_state"]
    late = [abs(s.error_x) + abs(s.error_y)
            for t, s in zip(tether.stamps, tether.messages) if t > 30]
    assert max(late) < 0.05                     # tether state settled near xi_d = 0


def test_exp2_vet_recovers_the_baseline_breaks(runs):
    _, vet = runs["exp2_perturbation", "vet"]
    _, base = runs["exp2_perturbation", "baseline"]
    assert vet["perturbation_start_s"] is not None
    assert not vet["formation_broken"] and vet["max_projected_distance_m"] < 0.6
    assert vet["recovery_time_s"] is not None and vet["mission_completed"]
    assert vet["recovery_time_s"] <= 5.0        # the paper's abstract: within 5 seconds
    assert base["formation_broken"] and not base["mission_completed"]


def test_exp2_sideways_both_views_lost_vet_recovers_the_baseline_breaks(runs):
    """Both lines of sight lost at once: the recovery (docs/tether_law.md) brings them back."""
    _, vet = runs["exp2_sideways", "vet"]
    _, base = runs["exp2_sideways", "baseline"]
    assert vet["los_lost_s"]["auv"] > 1.0 and vet["los_lost_s"]["asv"] > 1.0
    assert not vet["formation_broken"]     # (S is still on its way at 60 s: it waited for U)
    assert vet["recovery_time_s"] is not None and vet["recovery_time_s"] <= 8.0
    assert base["formation_broken"]


def test_exp3_vet_completes_the_lawnmower_within_0_2_m(runs):
    _, m = runs["exp3_lawnmower", "vet"]
    assert m["mission_completed"] and m["max_projected_distance_m"] < 0.2


def test_dropout_vet_holds_the_baseline_breaks(runs):
    _, vet = runs["dropout", "vet"]
    _, base = runs["dropout", "baseline"]
    assert vet["los_lost_s"]["auv"] >= 4.5 and vet["los_lost_s"]["asv"] < 0.5   # U blind, S not
    assert not vet["formation_broken"] and vet["max_projected_distance_m"] < 0.3
    assert base["formation_broken"]


def test_a_bad_scenario_is_refused_before_anything_starts(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((SCENARIOS / "exp1_nominal.yaml").read_text().replace("parameters: sim",
                                                                         "parameters: pool"))
    result = subprocess.run([str(ROOT / "caves"), "run", str(bad), "--out", str(tmp_path / "o")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 1 and "parameters: expected one of sim | tank" in result.stderr


def assert_equal_to_the_in_process_loop(bag: Path, scenario: str) -> None:
    """The ROS run's ground truth is the in-process loop's (caves_sim.closed_loop), to 1e-9 m:
    the residue is the nanosecond rounding of ROS stamps and the IMU's quaternion round trip."""
    from caves_common.config import load_config
    from caves_sim.closed_loop import run
    from caves_sim.scenario import load_scenario
    from caves_sim.sim_config import load_sim_config
    auv, asv = final_positions(bag)
    trace = run(load_config(str(ROOT / "config" / "vet.yaml")),
                load_sim_config(str(ROOT / "config" / "sim.yaml")),
                load_scenario(str(SCENARIOS / (scenario + ".yaml"))), "vet")
    assert len(trace.auv) == len(auv) and len(trace.asv) == len(asv)
    assert np.allclose(np.array(trace.auv)[:, :3], auv, rtol=0.0, atol=1e-9)
    assert np.allclose(np.array(trace.asv)[:, :3], asv, rtol=0.0, atol=1e-9)


def test_a_run_on_a_fully_loaded_machine_is_the_same_run(runs, tmp_path):
    """exp2 again while busy processes hold every core: the bag is complete (./caves run checked
    it), the ground truth is the idle run's bit for bit (deterministic for a seed) and the
    in-process loop's, the metrics are the idle run's. (exp2's mirrored push and the campaigns'
    variants are judged in process on the strength of this equality: tests/unit/
    caves_experiments/test_inprocess_runs.py.)"""
    busy = busy_processes()
    try:
        loaded = caves_run(tmp_path, "exp2_perturbation", "vet")
    finally:
        stop_busy(busy)
    first, idle = runs["exp2_perturbation", "vet"]
    for a, b in zip(final_positions(first / "run.bag"), final_positions(tmp_path / "run.bag")):
        assert np.array_equal(a, b)
    assert_equal_to_the_in_process_loop(first / "run.bag", "exp2_perturbation")
    timing = {"wall_time_s", "real_time_factor", "run_wall_time_s"}
    assert {k: v for k, v in loaded.items() if k not in timing} == \
        {k: v for k, v in idle.items() if k not in timing}


def test_robots_in_other_namespaces_are_the_same_run(runs, tmp_path):
    """Namespaces come from the configuration: renamed in vet.yaml, `./caves run --config` puts
    both stacks there, the analysis reads the bag there, and nothing else changes."""
    import yaml
    tree = yaml.safe_load((ROOT / "config" / "vet.yaml").read_text())
    renamed = {tree["auv"]["namespace"]: "rov7", tree["asv"]["namespace"]: "boat3"}
    for robot in ("auv", "asv"):
        tree[robot]["namespace"] = renamed[tree[robot]["namespace"]]
    config = tmp_path / "renamed.yaml"
    config.write_text(yaml.safe_dump(tree))
    moved = caves_run(tmp_path / "run", "exp1_nominal", "vet", "--config", str(config))
    _, idle = runs["exp1_nominal", "vet"]

    def rename(topic: str) -> str:
        head, _, rest = topic[1:].partition("/")
        return "/%s/%s" % (renamed.get(head, head), rest)

    timing = {"wall_time_s", "real_time_factor", "run_wall_time_s"}
    assert {k: v for k, v in moved.items() if k not in timing | {"topics"}} == \
        {k: v for k, v in idle.items() if k not in timing | {"topics"}}
    assert moved["topics"] == {rename(t): v for t, v in idle["topics"].items()}
    recorded = set(record_times(tmp_path / "run" / "run.bag"))
    assert {"/rov7/tether_state", "/boat3/tether_state", "/boat3/path"} <= recorded
    assert not [t for t in recorded if t.split("/")[1] in renamed], sorted(recorded)
