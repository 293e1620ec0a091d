"""The paper's experiments closed in-process (world, cameras and the pure controllers): fast
checks of the physics and control together; the ROS runs in tests/integration are the judges."""
import numpy as np
import pytest

from caves_sim.closed_loop import run

from conftest import scenario


@pytest.fixture(scope="module")
def runs(config, sim_config):
    out = {}
    for name in ("exp1_nominal", "exp2_perturbation", "dropout"):
        for controller in ("vet", "baseline"):
            out[name, controller] = run(config, sim_config, scenario(name), controller)
    return out


def test_exp1_both_converge_to_the_goal(runs):
    trace = runs["exp1_nominal", "vet"]
    assert trace.asv[-1][:2] == pytest.approx([1.0, 1.0], abs=0.05)
    assert trace.auv[-1][:2] == pytest.approx([1.0, 1.0], abs=0.05)
    assert trace.auv[-1][2] == pytest.approx(-1.0, abs=0.08)
    assert trace.auv[-1][5] == pytest.approx(-1.57, abs=0.1)     # U turned with S


def test_exp2_vet_keeps_the_formation_the_baseline_breaks(runs):
    vet, base = runs["exp2_perturbation", "vet"], runs["exp2_perturbation", "baseline"]
    assert vet.projected_distance().max() < 0.6 and vet.projected_distance()[-1] < 0.1
    assert base.projected_distance()[-1] > 0.6


def test_dropout_vet_holds_the_baseline_breaks(runs):
    vet, base = runs["dropout", "vet"], runs["dropout", "baseline"]
    assert not all(vet.los["auv"]) and all(vet.los["asv"])   # U was blind, S was not
    assert vet.projected_distance().max() < 0.3
    assert base.projected_distance()[-1] > 0.6


def test_deterministic_for_a_seed(config, sim_config, runs):
    again = run(config, sim_config, scenario("exp2_perturbation"), "vet")
    assert np.array_equal(np.array(again.auv), np.array(runs["exp2_perturbation", "vet"].auv))
