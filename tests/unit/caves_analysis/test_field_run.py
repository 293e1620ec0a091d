"""Metrics of runs on the robots (caves_analysis.field_run), on constructed data."""
from types import SimpleNamespace

import numpy as np
import pytest

from caves_analysis.field_run import FieldRun, estimated_distance, field_metrics
from caves_analysis.metrics import MetricParams
from caves_analysis.pnp import Reconstruction
from caves_analysis.run_data import Tether


def pose(x, y):
    return SimpleNamespace(pose=SimpleNamespace(position=SimpleNamespace(x=x, y=y, z=0.0)))


def field_run(t, s_x, los, goal=(1.0, 0.0)):
    tether = Tether(t, np.zeros(len(t), dtype=int), np.array(los), np.zeros((len(t), 2)))
    return FieldRun({"asv": tether}, (t, [pose(x, 0.0) for x in s_x]), (t, []), goal, None, {})


def test_the_distance_is_u_reconstructed_against_s_slam_at_the_same_instants():
    t = np.arange(0.0, 10.0, 0.1)
    run = field_run(t, 0.1 * t, [True] * len(t))
    rec = Reconstruction(t[::2], np.stack([0.1 * t[::2] + 0.3, np.full(len(t[::2]), 0.4),
                                           np.full(len(t[::2]), -1.0)], axis=1))
    assert estimated_distance(run, rec) == pytest.approx(np.full(len(rec.t), 0.5))
    m = field_metrics(run, rec, MetricParams(break_distance_m=0.6))
    assert m["max_estimated_distance_m"] == pytest.approx(0.5)
    assert m["time_above_break_s"] == 0.0 and not m["formation_broken"]
    assert m["mission_completed"]                  # S ends at x = 0.99, within 0.1 m of the goal
    assert m["los_lost_s"] == {"asv": 0.0} and m["duration_s"] == pytest.approx(9.9)
    assert "auv_depth_m" not in m


def test_s_losing_u_for_good_breaks_the_formation_and_the_mission():
    t = np.arange(0.0, 20.0, 0.1)
    los = t < 10.0
    run = field_run(t, 0.1 * t, list(los))
    rec = Reconstruction(t[los], np.stack([0.1 * t[los] + 0.7, np.zeros(int(los.sum())),
                                           np.full(int(los.sum()), -1.0)], axis=1))
    m = field_metrics(run, rec, MetricParams(break_distance_m=0.6))
    assert m["formation_broken"] and not m["mission_completed"]
    assert m["time_above_break_s"] == pytest.approx(10.0, abs=0.11)
    assert m["los_lost_s"]["asv"] == pytest.approx(10.0, abs=0.11)


def test_no_reconstruction_leaves_the_distance_unknown():
    t = np.arange(0.0, 5.0, 0.1)
    m = field_metrics(field_run(t, 0.0 * t, [False] * len(t), goal=None),
                      Reconstruction(np.zeros(0), np.zeros((0, 3))))
    assert m["max_estimated_distance_m"] is None and m["reconstructed_images"] == 0
    assert not m["mission_completed"]


def test_a_hole_in_s_pose_is_left_out_not_bridged():
    # S moves on a curve; while its SLAM pose is missing (5-8 s) a straight-line bridge would put
    # it up to 0.5 m off. U's reconstruction is 0.3 m beside S throughout.
    t = np.arange(0.0, 10.0, 0.1)
    hole = (t >= 5.0) & (t < 8.0)
    x = np.sin(t)
    tether = Tether(t, np.zeros(len(t), dtype=int), np.ones(len(t), dtype=bool),
                    np.zeros((len(t), 2)))
    run = FieldRun({"asv": tether}, (t[~hole], [pose(v, 0.0) for v in x[~hole]]), (t, []),
                   None, None, {})
    rec = Reconstruction(t, np.stack([x, np.full(len(t), 0.3), np.full(len(t), -1.0)], axis=1))
    d = estimated_distance(run, rec)
    assert np.all(np.isnan(d[hole])) and d[~hole] == pytest.approx(np.full(int((~hole).sum()), 0.3))
    m = field_metrics(run, rec)
    assert m["max_estimated_distance_m"] == pytest.approx(0.3)
    assert m["paired_images"] == int((~hole).sum()) and m["reconstructed_images"] == len(t)
