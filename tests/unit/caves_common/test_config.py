"""Validation of config/vet.yaml: the shipped file passes; each bad edit is named by its key."""
import pytest

from caves_common.config import ConfigError, load_config, parse_config

from conftest import CONFIG_PATH, ROOT, assert_refused


def test_shipped_config_has_both_paper_parameter_sets():
    c = load_config(str(CONFIG_PATH))
    sim, tank = c.gains("sim"), c.gains("tank")
    assert (sim.k_safe_p, sim.k_elastic_p, sim.k_elastic_d) == (0.5, 1.0, 0.15)
    assert (sim.asv_kp, sim.asv_kd) == (5.0, 5.0)
    assert (tank.k_safe_p, tank.k_elastic_p, tank.k_elastic_d) == (0.35, 1.0, 0.15)
    assert (tank.asv_kp, tank.asv_kd) == (1.0, 0.5)
    for g in (sim, tank):
        assert (g.auv_kp, g.auv_kd) == (0.5, 0.15)
    assert c.auv.u_max["x"] == c.asv.u_max["x"] == 0.1
    assert c.auv.u_max["yaw"] == 0.2
    assert c.auv.setpoint == (-1.0, 0.0, 0.0)
    assert (c.camera.width, c.camera.height) == (640, 480)




@pytest.mark.parametrize("key,value,message", [
    ("parameter_sets.sim.tether.k_safe_p", 1.5, "parameter_sets.sim.tether.k_safe_p: K_s|p"),
    ("parameter_sets.tank.tether.k_elastic_p", 0.2, "parameter_sets.tank.tether.k_safe_p"),
    ("asv.u_max.x", 0.2, "asv.u_max.x: must equal auv.u_max.x"),
    ("asv.u_max.yaw", 0.3, "asv.u_max.yaw"),
    ("auv.u_max.z", -0.1, "auv.u_max.z: must be > 0"),
    ("auv.u_max.z", 0.0, "auv.u_max.z: must be > 0"),
    ("tether.lost_grace_s", -1.0, "tether.lost_grace_s"),
    ("tether.stale_timeout_s", "soon", "tether.stale_timeout_s: expected a finite number"),
    ("camera.width", 0, "camera.width"),
    ("camera.fx", float("nan"), "camera.fx"),
    ("tag_size_m", 0.0, "tag_size_m: must be > 0"),
    ("auv.setpoint.z", 1.0, "auv.setpoint.z"),
    ("auv.camera_mount.rpy", [0.0, 0.0], "auv.camera_mount.rpy: expected a list of 3"),
    ("asv.tag_id", 1, "asv.tag_id: must differ"),
    ("asv.tag_id", -3, "asv.tag_id: expected an integer"),
    ("asv.wait_when_lost", "yes", "asv.wait_when_lost"),
    ("asv.namespace", "bluerov", "asv.namespace"),
    ("auv.namespace", "blue rov", "auv.namespace"),
    ("parameter_sets.sim.asv.kd", KeyError, "parameter_sets.sim.asv.kd: missing"),
    ("tether.lost_grace", 1.0, "tether.lost_grace: unknown key"),
    ("auv.u_max.surge", 0.1, "auv.u_max.surge: unknown key"),
    ("colour", "red", "colour: unknown key"),
])
def test_bad_values_are_refused_naming_the_key(tree, key, value, message):
    assert_refused(parse_config, tree, key, value, message)


def test_unknown_parameter_set_is_named(config):
    with pytest.raises(ConfigError, match="parameter_set: 'pool'"):
        config.gains("pool")


def test_unknown_robot_is_named(config):
    with pytest.raises(ConfigError, match="robot"):
        config.robot("rov")


def test_unreadable_and_invalid_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(str(tmp_path / "missing.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("camera: [\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(str(bad))
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    with pytest.raises(ConfigError, match="expected a mapping"):
        load_config(str(empty))


def test_an_alias_bomb_in_tag_size_is_refused_at_once(tmp_path):
    """vet.yaml's tag_size_m as a 9^9-string alias bomb: refused by its expanded size."""
    from hostile import BOMB
    text = (ROOT / "config" / "vet.yaml").read_text()
    lines = [line for line in text.splitlines() if not line.startswith("tag_size_m:")]
    path = tmp_path / "vet.yaml"
    path.write_text(BOMB + "\n".join(lines) + "\ntag_size_m: *h\n")
    with pytest.raises(ConfigError, match="alias bomb"):
        load_config(str(path))


def test_a_large_value_in_a_parsed_tree_is_shown_abbreviated(tree):
    """A tree from rosparam is not read by load_yaml: its error message is still bounded."""
    tree["tag_size_m"] = [[list(range(1000))] * 1000] * 1000
    with pytest.raises(ConfigError) as refused:
        parse_config(tree)
    assert "tag_size_m" in str(refused.value) and len(str(refused.value)) < 400
