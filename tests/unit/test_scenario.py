"""Scenario files and config/sim.yaml: the shipped ones parse; bad keys are named."""

import pytest
import yaml

from caves_common.validation import ConfigError
from caves_sim.scenario import load_scenario, parse_scenario
from caves_sim.sim_config import parse_sim_config

from conftest import ROOT, assert_refused

SCENARIOS = sorted((ROOT / "config" / "scenarios").glob("*.yaml"))


def test_the_paper_experiments_are_shipped():
    names = {load_scenario(str(p)).name for p in SCENARIOS}
    assert {"exp1_nominal", "exp2_perturbation", "exp3_lawnmower", "dropout"} <= names


@pytest.fixture
def exp2():
    return yaml.safe_load((ROOT / "config" / "scenarios" / "exp2_perturbation.yaml").read_text())




@pytest.mark.parametrize("key,value,message", [
    ("camera_mode", "lidar", "camera_mode: expected one of geometric | render"),
    ("parameters", "pool", "parameters: expected one of sim | tank"),
    ("duration", -1.0, "duration: must be > 0"),
    ("seed", "seven", "seed: expected an integer"),
    ("auv.initial", [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], "auv.initial: z is up"),
    ("asv.initial", [0.0, 0.0], "asv.initial: expected a list of 3"),
    ("mission.type", "spiral", "mission.type: expected one of goal | waypoints | lawnmower"),
    ("mission.goal", KeyError, "mission.goal: missing"),
    ("perturbations.0.when", {"z_above": 1.0}, "perturbations[0].when: expected exactly one of"),
    ("perturbations.0.robot", "rov", "perturbations[0].robot: expected one of auv | asv"),
    ("perturbations.0.duration", 0.0, "perturbations[0].duration: must be > 0"),
    ("perturbations.0.force", [1.0, 2.0], "perturbations[0].force: expected a list of 3"),
    ("colour", "blue", "colour: unknown key"),
    ("dropouts", [{"camera": "auv", "probability": 1.5}],
     "dropouts[0].probability: must be in [0, 1]"),
    ("dropouts", [{"camera": "auv", "start": 1.0}], "dropouts[0].duration: missing"),
    ("currents", [{"robot": "auv", "velocity": [0.1, 0.0]}], "currents[0].velocity"),
    ("break_distance_m", 0.0, "break_distance_m: must be > 0"),
])
def test_bad_scenarios_are_refused_naming_the_key(exp2, key, value, message):
    assert_refused(parse_scenario, exp2, key, value, message)


def test_lawnmower_and_waypoint_missions(exp2):
    exp2["mission"] = {"type": "waypoints", "points": [[0, 1, 0], [1, 1, 0]]}
    assert len(parse_scenario(exp2).mission.points) == 2
    exp2["mission"] = {"type": "lawnmower", "spacing": 0.5, "margin": 0.2}
    assert parse_scenario(exp2).mission.spacing == 0.5


@pytest.fixture
def sim_tree():
    return yaml.safe_load((ROOT / "config" / "sim.yaml").read_text())


@pytest.mark.parametrize("key,value,message", [
    ("step_s", 0.1, "step_s: must not exceed one camera frame"),
    ("auv.linear_damping", [-1.0, 0, 0, 0, 0, 0], "auv.linear_damping: positive magnitudes"),
    ("auv.mass", 0.0, "auv.mass: must be > 0"),
    ("asv.thrusters", [], "asv.thrusters: expected a non-empty list"),
    ("tank.x", [2.0, 1.0], "tank.x: expected [low, high]"),
    ("cameras.render.washout", 1.5, "cameras.render.washout"),
    ("sensors.gps", 1.0, "sensors.gps: unknown key"),
])
def test_bad_sim_configs_are_refused_naming_the_key(sim_tree, key, value, message):
    assert_refused(parse_sim_config, sim_tree, key, value, message)


def test_thruster_direction_must_be_a_unit_vector(sim_tree):
    sim_tree["auv"]["thrusters"][0]["direction"] = [1.0, 1.0, 0.0]
    with pytest.raises(ConfigError, match=r"auv.thrusters\[0\].direction: must be a unit vector"):
        parse_sim_config(sim_tree)
