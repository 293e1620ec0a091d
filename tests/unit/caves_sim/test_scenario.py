"""Scenario files and config/sim.yaml: the shipped ones parse; bad keys are named."""
import os

import pytest
import yaml

from caves_common.validation import MAX_YAML_BYTES, ConfigError, brief, load_yaml
from caves_sim.scenario import load_scenario, parse_scenario
from caves_sim.sim_config import parse_sim_config

from conftest import ROOT, assert_refused
from hostile import BOMB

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
    ("water", {"visibility_m": 4.0}, "water.visibility_m: unknown key"),
    ("water", {"beam_attenuation_per_m": 3.0, "halo": 1}, "water.halo: unknown key"),
    ("water", {"beam_attenuation_per_m": 3.0, "scattering_albedo": 1.5},
     "water.scattering_albedo: must be in [0, 1]"),
    ("water", "murky pond", "water: expected a preset name or a mapping"),
    ("dropouts", [{"camera": "auv", "probability": 1.5}],
     "dropouts[0].probability: must be in [0, 1]"),
    ("dropouts", [{"camera": "auv", "start": 1.0}], "dropouts[0].duration: missing"),
    ("currents", [{"robot": "auv", "velocity": [0.1, 0.0]}], "currents[0].velocity"),
    ("break_distance_m", 0.0, "break_distance_m: must be > 0"),
    ("duration", 1e9, "s is over the limit of 3600 s"),
    ("seed", 2 ** 64, "seed: expected an integer in"),
    ("description", ["not", "text"], "description: expected text"),
    ("name", "x" * 201, "name: expected a non-empty string of at most 200"),
    ("dropouts", [{"camera": "auv", "start": 1.0, "duration": 1.0}] * 1001,
     "dropouts: 1001 entries, over the limit of 1000"),
    ("mission", {"type": "lawnmower", "spacing": 1e-9, "margin": 0.1},
     "mission.spacing: 1e-09 m is under the limit of 0.05 m"),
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
    ("cameras.render.jpeg_quality", 101, "cameras.render.jpeg_quality: must be in [0, 100]"),
    ("cameras.render.scene.auv.tag_white_grey", 5.0, "cameras.render.scene.auv: tag_white_grey"),
    ("cameras.render.visibility_m", 4.0, "cameras.render.visibility_m: unknown key"),
    ("water.default", "lake", "water.default: unknown water 'lake'"),
    ("water.presets.tank.beam_attenuation_per_m", 0.0, "beam_attenuation_per_m: must be > 0"),
    ("water.presets.tank.turbidity", 1.0, "water.presets.tank.turbidity: unknown key"),
    ("sensors.gps", 1.0, "sensors.gps: unknown key"),
])
def test_bad_sim_configs_are_refused_naming_the_key(sim_tree, key, value, message):
    assert_refused(parse_sim_config, sim_tree, key, value, message)


def test_water_is_a_preset_by_name_or_a_mapping(exp2, sim_config):
    assert parse_scenario(exp2).water is None
    assert sim_config.water(None).name == "tank"
    exp2["water"] = "murky_pond"
    scenario = parse_scenario(exp2)
    murky = sim_config.water(scenario.water)
    assert murky.beam_attenuation_per_m == 3.0
    assert murky.sighting_range_m == pytest.approx(1.6)
    exp2["water"] = {"beam_attenuation_per_m": 2.0, "patchiness": 0.0}
    own = sim_config.water(parse_scenario(exp2).water)
    assert (own.beam_attenuation_per_m, own.patchiness, own.backscatter_per_m) == (2.0, 0.0, 2.0)
    exp2["water"] = "lake"
    with pytest.raises(ConfigError, match="water: unknown water 'lake' \\(presets: tank, "):
        sim_config.water(parse_scenario(exp2).water)


def test_thruster_direction_must_be_a_unit_vector(sim_tree):
    sim_tree["auv"]["thrusters"][0]["direction"] = [1.0, 1.0, 0.0]
    with pytest.raises(ConfigError, match=r"auv.thrusters\[0\].direction: must be a unit vector"):
        parse_sim_config(sim_tree)




@pytest.mark.parametrize("key", ["description", "seed", "name", "duration"])
def test_an_alias_bomb_in_a_scenario_is_refused_at_once(tmp_path, key):
    """A few hundred bytes expanding to 9^9 strings: the expanded size is counted (memoised) and
    the file refused naming the limit, before any error message formats the value (which used
    to take 8-12 s and 1 GB, then a MemoryError)."""
    tree = yaml.safe_load((ROOT / "config" / "scenarios" / "exp2_perturbation.yaml").read_text())
    tree.pop(key)
    path = tmp_path / "bomb.yaml"
    path.write_text(BOMB + yaml.safe_dump(tree) + "%s: *h\n" % key)
    with pytest.raises(ConfigError, match="over the limit of 100000 .*alias bomb"):
        load_scenario(str(path))


def test_many_perturbations_by_alias_are_bounded_too(tmp_path):
    """100,000 perturbations written as aliases of one (300 KB): over the expanded-size limit."""
    path = tmp_path / "many.yaml"
    text = (ROOT / "config" / "scenarios" / "exp2_perturbation.yaml").read_text()
    tree = yaml.safe_load(text)
    one = yaml.safe_dump(tree["perturbations"][0], default_flow_style=True).strip()
    tree.pop("perturbations")
    path.write_text(yaml.safe_dump(tree) + "p: &p %s\nperturbations: [%s]\n"
                    % (one, ", ".join(["*p"] * 100_000)))
    with pytest.raises(ConfigError, match="over the limit"):
        load_scenario(str(path))


def test_a_fifo_or_a_directory_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "scenario.yaml"
    os.mkfifo(fifo)
    with pytest.raises(ConfigError, match="not a regular file"):
        load_scenario(str(fifo))
    with pytest.raises(ConfigError, match="not a regular file"):
        load_scenario(str(tmp_path))


def test_a_file_over_the_size_limit_is_refused(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("description: '%s'\n" % ("x" * (MAX_YAML_BYTES + 1)))
    with pytest.raises(ConfigError, match="over the limit of 1048576"):
        load_scenario(str(path))


def test_a_recursive_alias_is_refused(tmp_path):
    path = tmp_path / "loop.yaml"
    path.write_text("a: &a [*a]\n")
    with pytest.raises(ConfigError, match="alias"):
        load_yaml(str(path))


def test_brief_is_bounded_for_a_shared_tree():
    level = ["lol"] * 9
    for _ in range(8):
        level = [level] * 9          # 9^9 leaves, shared: repr() would never end
    text = brief(level)
    assert len(text) < 400 and "..." in text


def test_an_integer_too_long_to_read_is_a_config_error(tmp_path):
    path = tmp_path / "digits.yaml"
    path.write_text("seed: %s\n" % ("9" * 5000))
    with pytest.raises(ConfigError, match="cannot be read"):
        load_yaml(str(path))


def test_a_seed_too_long_to_print_is_named_briefly(exp2):
    assert_refused(parse_scenario, exp2, "seed", 10 ** 5000,
                   "seed: expected an integer in [0, 2^32), got an integer of 16610 bits")
