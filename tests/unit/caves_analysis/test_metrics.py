"""Run metrics on small bags written with rosbags, where the answer is known by construction."""
import numpy as np
import pytest

from caves_analysis.bagio import BagError
from caves_analysis.metrics import metrics_of
from caves_analysis.run_data import RunData, Topics
from caves_common.config import load_config

from bag_factory import write_run
from conftest import ROOT

DT = 0.1
T = np.arange(0.0, 30.0, DT)


TOPICS = Topics.of(load_config(str(ROOT / "config" / "vet.yaml")))


def compute_metrics(bag):
    return metrics_of(RunData.load(bag, TOPICS))


def run_bag(tmp_path, distance, los_auv=None, los_asv=None, force=None, cmd=None, goal=(0.0, 3.0),
            asv_y=None, skip=(), name="run.bag", holes=None):
    n = len(T)
    asv = np.zeros((n, 2))
    asv[:, 1] = np.linspace(0.0, 3.0, n) if asv_y is None else asv_y
    auv = asv.copy()
    auv[:, 0] -= distance          # U displaced in -x by `distance`
    ones = np.ones(n, dtype=bool)
    return write_run(tmp_path / name, T, auv, asv,
                     ones if los_auv is None else los_auv, ones if los_asv is None else los_asv,
                     np.zeros(n) if force is None else force, np.zeros(n) if cmd is None else cmd,
                     goal, skip, holes)


def test_projected_distance_and_a_kept_formation(tmp_path):
    d = 0.1 + 0.05 * np.sin(T)
    m = compute_metrics(run_bag(tmp_path, d))
    assert m["max_projected_distance_m"] == pytest.approx(0.15, abs=1e-3)
    assert not m["formation_broken"] and m["mission_completed"]
    assert m["recovery_time_s"] is None and m["perturbation_start_s"] is None
    assert m["los_lost_s"] == {"auv": 0.0, "asv": 0.0}
    assert m["sim_time_s"] == pytest.approx(30.0)


def test_recovery_time_from_the_perturbation_start(tmp_path):
    # 0.1 m before; pushed out from t = 10 s to 0.5 m; back to 0.1 m at t = 16 s and stays
    d = np.where(T < 10.0, 0.1, np.where(T < 16.0, 0.1 + 0.4 * np.sin(np.pi * (T - 10) / 6), 0.1))
    force = np.where((T >= 10.0) & (T < 12.0), -15.0, 0.0)
    m = compute_metrics(run_bag(tmp_path, d, force=force))
    assert m["perturbation_start_s"] == pytest.approx(10.0)
    # back within 5 cm of the pre-perturbation 0.1 m when sin(pi (t-10)/6) < 1/8
    expected = 6.0 - 6.0 / np.pi * np.arcsin(0.05 / 0.4)
    assert m["recovery_time_s"] == pytest.approx(expected, abs=2 * DT)
    assert not m["formation_broken"]


def test_break_beyond_the_threshold_without_coming_back(tmp_path):
    d = np.where(T < 10.0, 0.1, np.minimum(0.1 + 0.2 * (T - 10.0), 2.0))
    force = np.where((T >= 9.0) & (T < 11.0), -15.0, 0.0)
    m = compute_metrics(run_bag(tmp_path, d, force=force))
    assert m["formation_broken"] and not m["mission_completed"]
    assert m["recovery_time_s"] is None
    assert m["time_above_break_s"] == pytest.approx(30.0 - 12.5, abs=2 * DT)


def test_a_dip_over_the_threshold_that_comes_back_is_not_a_break(tmp_path):
    d = np.where((T > 10.0) & (T < 12.0), 0.7, 0.1)
    assert not compute_metrics(run_bag(tmp_path, d))["formation_broken"]


def test_loss_intervals_and_line_of_sight_lost_for_good(tmp_path):
    los_auv = ~((T >= 5.0) & (T < 8.0))              # 3 s blind, then back
    los_asv = T < 20.0                               # lost for the last 10 s
    m = compute_metrics(run_bag(tmp_path, np.full(len(T), 0.1), los_auv=los_auv, los_asv=los_asv))
    assert m["los_lost_s"]["auv"] == pytest.approx(3.0, abs=1e-6)
    assert m["los_lost_s"]["asv"] == pytest.approx(9.9, abs=1e-6)
    assert not m["formation_broken"]                 # one camera still sees
    both = compute_metrics(run_bag(tmp_path, np.full(len(T), 0.1), los_auv=los_asv,
                                   los_asv=los_asv, name="both.bag"))
    assert both["formation_broken"]


def test_mission_not_completed_when_s_stops_short(tmp_path):
    m = compute_metrics(run_bag(tmp_path, np.full(len(T), 0.1), asv_y=np.linspace(0, 2.5, len(T))))
    assert not m["mission_completed"]


def test_settling_time_from_the_ground_truth_velocity(tmp_path):
    speed = np.where(T < 12.0, 0.1, 0.001)
    m = compute_metrics(run_bag(tmp_path, np.full(len(T), 0.1), cmd=speed, asv_y=np.zeros(len(T))))
    assert m["settling_time_s"] == pytest.approx(12.0, abs=DT)


def test_a_bag_missing_a_topic_gives_a_clear_error(tmp_path):
    bag = run_bag(tmp_path, np.full(len(T), 0.1), skip=("/sim/asv/ground_truth",))
    with pytest.raises(BagError, match="lacks the topic /sim/asv/ground_truth"):
        compute_metrics(bag)
    with pytest.raises(BagError, match="no bag at"):
        compute_metrics(tmp_path / "none.bag")


def test_holes_in_one_robots_topic_pair_by_stamp_and_are_reported(tmp_path):
    # S moves along y and U trails it by a constant 0.1 m. Pairing U's i-th sample with S's i-th
    # after S lost 2.9 s would compare positions seconds apart (the old bug: ~0.29 m here).
    hole = (T >= 9.0) & (T < 11.9)
    speed_y = np.linspace(0.0, 3.0, len(T))
    bag = run_bag(tmp_path, np.full(len(T), 0.1), asv_y=speed_y,
                  holes={"/sim/asv/ground_truth": hole, "/mallard/tether_state": hole})
    m = compute_metrics(bag)
    assert m["max_projected_distance_m"] == pytest.approx(0.1, abs=1e-9)
    assert m["samples"] == len(T) - int(hole.sum())
    truth = m["topics"]["/sim/asv/ground_truth"]
    assert truth["gaps"] == 1 and truth["missing_samples"] == int(hole.sum())
    assert truth["gap_list"][0]["after_s"] == pytest.approx(8.9)
    assert truth["gap_list"][0]["before_s"] == pytest.approx(11.9)
    assert m["topics"]["/sim/auv/ground_truth"]["gaps"] == 0
    assert m["gaps"] == 2                            # S's truth and S's tether states
    assert m["los_lost_s"]["asv"] == 0.0


def test_line_of_sight_time_is_not_carried_across_a_hole(tmp_path):
    los_auv = ~((T >= 5.0) & (T < 8.0))              # 3 s blind, of which 1 s is not recorded
    hole = (T >= 6.0) & (T < 7.0)
    m = compute_metrics(run_bag(tmp_path, np.full(len(T), 0.1), los_auv=los_auv,
                                holes={"/bluerov/tether_state": hole}))
    assert m["los_lost_s"]["auv"] == pytest.approx(2.0 - DT, abs=1e-6)
    assert m["topics"]["/bluerov/tether_state"]["missing_samples"] == int(hole.sum())
