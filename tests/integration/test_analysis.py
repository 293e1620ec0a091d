"""Analysis of recorded runs: ./caves analyze (figures, metrics, PnP ground truth), the report,
and a campaign on a tiny grid."""
import csv
import json
import os
import subprocess

import pytest
import yaml

from conftest import ROOT

SCENARIOS = ROOT / "config" / "scenarios"
PNP_RMS_LIMIT_M = 0.02      # stated in docs/analysis.md


# the tests sharing exp2_bag run in one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group(__name__)


@pytest.fixture(scope="module")
def exp2_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp2")
    result = subprocess.run([str(ROOT / "caves"), "run", str(SCENARIOS / "exp2_perturbation.yaml"),
                             "--controller", "vet", "--out", str(out)],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    return out / "run.bag"


def analyze(*args, env=None):
    return subprocess.run([str(ROOT / "caves"), "analyze", *map(str, args)], capture_output=True,
                          text=True, timeout=300, env=env)


def test_analyze_without_a_ros_environment(exp2_bag, tmp_path):
    bare = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/root")}   # nothing sourced
    result = analyze(exp2_bag, "--out", tmp_path, env=bare)
    assert result.returncode == 0, result.stderr
    out = tmp_path / exp2_bag.parent.name
    m = json.loads((out / "metrics.json").read_text())
    assert not m["formation_broken"] and m["perturbation_start_s"] is not None
    for name in ("trajectories", "distance", "tether", "velocities"):
        png = out / ("%s.png" % name)
        assert png.stat().st_size > 10000, name            # a drawn figure, not an empty canvas
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_pnp_reconstruction_matches_the_ground_truth(exp2_bag, tmp_path):
    assert analyze(exp2_bag, "--out", tmp_path).returncode == 0
    m = json.loads((tmp_path / exp2_bag.parent.name / "metrics.json").read_text())
    err = m["pnp_reconstruction"]["error"]
    assert err["samples"] > 1000
    assert err["horizontal_rms_m"] < PNP_RMS_LIMIT_M and err["vertical_rms_m"] < PNP_RMS_LIMIT_M


def test_analyze_reports_a_missing_topic(tmp_path):
    import numpy as np

    from bag_factory import write_run
    t = np.arange(0.0, 2.0, 0.1)
    xy = np.zeros((len(t), 2))
    ones = np.ones(len(t), dtype=bool)
    bag = write_run(tmp_path / "partial.bag", t, xy, xy, ones, ones, np.zeros(len(t)),
                    np.zeros(len(t)), (0.0, 0.0), skip=("/mallard/tether_state",))
    result = analyze(bag, "--out", tmp_path / "out")
    assert result.returncode == 1
    assert "lacks the topic /mallard/tether_state" in result.stderr


def test_report_is_self_contained(exp2_bag, tmp_path):
    from caves_analysis.analysis import analyze as analyze_bag
    from caves_experiments.report import write_report
    run_dir = tmp_path / "exp2_perturbation_vet"
    run_dir.mkdir()
    metrics = analyze_bag(exp2_bag, run_dir, ROOT / "config" / "vet.yaml")
    metrics["real_time_factor"] = 10.0
    page = write_report(tmp_path / "report.html", {"exp2_perturbation": "the push"},
                        {("exp2_perturbation", "vet"): (run_dir, metrics)},
                        [("a claim", True, "1.0 m")], {})
    text = page.read_text()
    assert text.count("data:image/png;base64,") == 3 and "src=\"http" not in text
    assert "a claim" in text and "exp2_perturbation" in text


def test_campaign_on_a_tiny_grid_through_both_engines(tmp_path):
    """The same two trials (three controllers each) through the in-process engine and through
    full ROS runs: the same rows, the same verdicts, the same metrics (to 1e-6: the ROS runs
    equal the in-process loop to 1e-9)."""
    from caves_experiments.campaign import variants
    base = yaml.safe_load((SCENARIOS / "exp2_perturbation.yaml").read_text())
    base["duration"] = 20.0
    assert variants(base, 3, 5) == variants(base, 3, 5)            # reproducible from the seed
    assert variants(base, 3, 5) != variants(base, 3, 6)
    scenario = tmp_path / "short.yaml"
    scenario.write_text(yaml.safe_dump(base))
    rows = {}
    for engine in ("inprocess", "ros"):
        result = subprocess.run([str(ROOT / "caves"), "campaign", str(scenario), "--trials", "2",
                                 "--jobs", "2", "--out", str(tmp_path / engine), "--seed", "5",
                                 "--engine", engine], capture_output=True, text=True, timeout=900)
        assert result.returncode == 0, result.stdout + result.stderr
        assert "ETA" in result.stdout and "formation kept in" in result.stdout
        rows[engine] = list(csv.DictReader(open(tmp_path / engine / "campaign.csv")))
        assert (tmp_path / engine / "survival.png").stat().st_size > 10000
    inprocess, ros = rows["inprocess"], rows["ros"]
    assert [(r["trial"], r["controller"]) for r in inprocess] == [
        ("0", "vet"), ("0", "vet_paper"), ("0", "baseline"),
        ("1", "vet"), ("1", "vet_paper"), ("1", "baseline")]
    assert all(r["status"] == "ok" for r in inprocess + ros)
    for a, b in zip(inprocess, ros):
        assert (a["trial"], a["controller"], a["formation_broken"]) == \
            (b["trial"], b["controller"], b["formation_broken"])
        assert float(a["max_projected_distance_m"]) == pytest.approx(
            float(b["max_projected_distance_m"]), abs=1e-6)
        assert (a["recovery_time_s"] == "") == (b["recovery_time_s"] == "")
        if a["recovery_time_s"]:
            assert float(a["recovery_time_s"]) == pytest.approx(float(b["recovery_time_s"]),
                                                                abs=1e-6)
    trial0 = variants(base, 2, 5)[0]["perturbations"][0]
    assert float(inprocess[0]["time_s"]) == trial0["when"]["time"]


def test_a_bag_with_an_injected_gap_is_refused_by_the_run_check_and_paired_by_analyze(exp2_bag,
                                                                                      tmp_path):
    import numpy as np

    from caves_analysis.run_data import RunData, Topics
    from caves_common.config import load_config
    from caves_experiments.runner import RunError, verify_frames

    from bag_factory import copy_with_hole
    gapped = copy_with_hole(exp2_bag, tmp_path / "gapped.bag", "/sim/asv/ground_truth", 19.99,
                            22.89)
    topics = Topics.of(load_config(str(ROOT / "config" / "vet.yaml")))
    intact, holed = RunData.load(exp2_bag, topics), RunData.load(gapped, topics)
    verify_frames(intact, topics, exp2_bag, 1800, 30.0)    # the recorded run is complete
    with pytest.raises(RunError, match=r"/sim/asv/ground_truth: 87 of 1800 frames missing, the "
                                       r"first gap at t = 20\.000 s \(87 frames\)"):
        verify_frames(holed, topics, gapped, 1800, 30.0)
    # analysis pairs U and S by stamp: the distances are those of the intact run at the instants
    # both robots still hold, never U now against S seconds later
    kept = ~((intact.t >= 19.99) & (intact.t < 22.89))                 # frames 600-686
    assert np.array_equal(holed.t, intact.t[kept])
    assert np.array_equal(holed.projected_distance, intact.projected_distance[kept])
    result = analyze(gapped, "--out", tmp_path / "a")
    assert result.returncode == 0, result.stderr
    assert "GAPS /sim/asv/ground_truth: 1 (87 of ~1800 samples missing)" in result.stdout
    m = json.loads((tmp_path / "a" / "gapped" / "metrics.json").read_text())
    assert m["gaps"] == 1 and m["samples"] == 1800 - 87
    assert m["topics"]["/sim/asv/ground_truth"]["gap_list"][0]["length_s"] == pytest.approx(
        2.9 + 1 / 30, abs=1e-6)
    assert m["max_projected_distance_m"] <= float(np.max(intact.projected_distance))
