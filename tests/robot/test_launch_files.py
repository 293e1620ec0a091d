"""launch/auv.launch and launch/asv.launch resolve with no hardware: the nodes, their executables,
namespaces, respawn and required flags, the FCU URL, camera device and parameter set from the
args, configurations that pass validation, and bags with what the analysis needs."""
import os
import shlex
import subprocess

import pytest

from caves_analysis.run_data import Topics
from caves_bridge.bridge_config import parse_bridge_config
from caves_common.config import load_config, parse_config

from conftest import ROOT

ROBOTS = {
    "auv": dict(ns="/bluerov/", other="mallard", nodes={"vision_manager", "camera", "tag_detector",
                                                          "mounting_tf", "vet_controller",
                                                          "fcu_bridge", "record"},
                recorded={"/bluerov/tether_state", "/bluerov/cmd_vel", "/bluerov/tag_detections",
                          "/bluerov/depth", "/bluerov/imu/data"}),
    "asv": dict(ns="/mallard/", other="bluerov", nodes={"vision_manager", "camera", "tag_detector",
                                                          "mounting_tf", "vet_controller",
                                                          "mission_planner", "fcu_bridge",
                                                          "record"},
                recorded={"/mallard/tether_state", "/mallard/cmd_vel", "/mallard/tag_detections",
                          "/slam/pose", "/mallard/path"}),
}
RESPAWN = {"vision_manager", "camera", "tag_detector", "fcu_bridge", "record"}
REQUIRED = {"mounting_tf", "vet_controller", "mission_planner"}


def launch_args(robot):
    args = ["fcu_url:=udpin:0.0.0.0:14550", "camera_device:=/dev/video3", "parameter_set:=sim"]
    return args + (["pose_topic:=/slam/pose"] if robot == "asv" else [])


def roslaunch(*args) -> str:
    result = subprocess.run(["roslaunch"] + list(args), capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return result.stdout


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_roslaunch_lists_the_nodes_and_resolves_each_executable(robot):
    path = str(ROOT / "launch" / ("%s.launch" % robot))
    nodes = roslaunch("--nodes", path, *launch_args(robot)).split()
    expected = ROBOTS[robot]
    assert {n[len(expected["ns"]):] for n in nodes} == expected["nodes"]
    assert all(n.startswith(expected["ns"]) for n in nodes)
    for node in nodes:
        command = shlex.split(roslaunch("--args", node, path, *launch_args(robot)))
        executable = next(w for w in command if "=" not in w.split("/")[0])
        assert os.access(executable, os.X_OK), "%s: %s is not executable" % (node, executable)


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_the_launch_configuration(robot):
    import roslaunch.config
    path = str(ROOT / "launch" / ("%s.launch" % robot))
    config = roslaunch.config.load_config_default([(path, launch_args(robot))], None)
    expected, ns = ROBOTS[robot], ROBOTS[robot]["ns"]
    nodes = {n.name: n for n in config.nodes}
    for name, node in nodes.items():
        assert node.namespace == ns
        assert node.respawn == (name in RESPAWN) and node.required == (name in REQUIRED), name
        text = " ".join([node.args] + [a + " " + b for a, b in node.remap_args])
        assert "/" + expected["other"] not in text, "%s reads the other robot: %s" % (name, text)
    params = {k: p.value for k, p in config.params.items()}
    assert params[ns + "fcu_bridge/fcu_url"] == "udpin:0.0.0.0:14550"
    assert params[ns + "camera/device"] == "/dev/video3"
    assert params[ns + "vet_controller/parameter_set"] == "sim"
    # what the nodes will read passes their own start-up validation
    vet = parse_config(params_under(params, ns + "vet_controller/vet/"))
    assert vet.robot(robot).namespace == ns.strip("/")
    parse_bridge_config(params_under(params, ns + "fcu_bridge/bridge/"),
                        params[ns + "fcu_bridge/fcu_url"])
    assert params[ns + "camera/camera_info_url"].startswith("file://")
    assert os.path.exists(params[ns + "camera/camera_info_url"][len("file://"):])
    record = nodes["record"].args.split()
    assert expected["recorded"] | {"/diagnostics"} <= set(record)
    # sized for the recorded topics (launch/record.launch): an explicit buffer and small chunks
    assert record[record.index("-b") + 1] == "64" and "--chunksize=128" in record
    if robot == "asv":
        assert ["pose", "/slam/pose"] in nodes["vet_controller"].remap_args
        assert ["pose", "/slam/pose"] in nodes["mission_planner"].remap_args
        assert params_under(params, ns + "mission_planner/mission/")["type"] == "lawnmower"


def params_under(params, prefix):
    """The nested tree of the parameters below prefix, as rospy.get_param would return it."""
    tree = {}
    for key, value in params.items():
        if key.startswith(prefix):
            node = tree
            *parents, leaf = key[len(prefix):].split("/")
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = value
    return tree


def swapped_config(tmp_path):
    import yaml
    tree = yaml.safe_load((ROOT / "config" / "vet.yaml").read_text())
    tree["auv"]["tag_id"], tree["asv"]["tag_id"] = tree["asv"]["tag_id"], tree["auv"]["tag_id"]
    path = tmp_path / "swapped.yaml"
    path.write_text(yaml.safe_dump(tree))
    return path, tree


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_the_detector_reports_the_tag_the_configuration_gives_the_other_robot(robot, tmp_path):
    """One source for the tag ids: swapped in vet.yaml, the detector's whitelist follows."""
    import roslaunch.config
    path = str(ROOT / "launch" / ("%s.launch" % robot))
    other = "asv" if robot == "auv" else "auv"
    swapped, tree = swapped_config(tmp_path)
    for config_file, expected in ((ROOT / "config" / "vet.yaml", None), (swapped, tree)):
        config = roslaunch.config.load_config_default(
            [(path, launch_args(robot) + ["vet_config:=%s" % config_file])], None)
        whitelist = config.params[ROBOTS[robot]["ns"] + "tag_detector/id_whitelist"].value
        if expected is None:
            expected = parse_config(params_under({k: p.value for k, p in config.params.items()},
                                                 ROBOTS[robot]["ns"] + "vet_controller/vet/"))
            assert whitelist == [expected.robot(other).tag_id]
        else:
            assert whitelist == [tree[other]["tag_id"]]


def test_the_detectors_pose_takes_the_tag_size_from_the_configuration(tmp_path):
    """One source for the tag's size: with estimate_pose the detector's ~tag_size_m is
    vet.yaml's (none in detector.yaml)."""
    import roslaunch.config
    import yaml
    tree = yaml.safe_load((ROOT / "config" / "vet.yaml").read_text())
    tree["tag_size_m"] = 0.2
    bigger = tmp_path / "bigger.yaml"
    bigger.write_text(yaml.safe_dump(tree))
    assert "tag_size_m" not in yaml.safe_load((ROOT / "config" / "detector.yaml").read_text())
    path = str(ROOT / "launch" / "detector.launch")
    for args, expected in ((["estimate_pose:=true"], load_config(str(ROOT / "config" /
                                                                     "vet.yaml")).tag_size_m),
                           (["estimate_pose:=true", "vet_config:=%s" % bigger], 0.2)):
        params = roslaunch.config.load_config_default([(path, args)], None).params
        assert params["/tag_detector/tag_size_m"].value == pytest.approx(expected)
    params = roslaunch.config.load_config_default([(path, [])], None).params
    assert "/tag_detector/tag_size_m" not in params   # no pose: not asked for


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_a_refused_configuration_makes_roslaunch_exit_non_zero_naming_the_key(ros, robot, tmp_path):
    import yaml
    tree = yaml.safe_load((ROOT / "config" / "vet.yaml").read_text())
    tree["tether"]["surprise"] = 1.0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(tree))
    result = subprocess.run(["roslaunch", str(ROOT / "launch" / ("%s.launch" % robot))]
                            + launch_args(robot) + ["vet_config:=%s" % bad],
                            capture_output=True, text=True, timeout=120, env=ros)
    assert result.returncode != 0
    assert "tether.surprise: unknown key" in result.stdout + result.stderr


def renamed_config(tmp_path):
    """vet.yaml with both robots in other namespaces."""
    import yaml
    tree = yaml.safe_load((ROOT / "config" / "vet.yaml").read_text())
    tree["auv"]["namespace"], tree["asv"]["namespace"] = "rov7", "boat3"
    path = tmp_path / "renamed.yaml"
    path.write_text(yaml.safe_dump(tree))
    return path, parse_config(tree)


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_the_stack_follows_the_namespace_the_configuration_gives(robot, tmp_path):
    """Every node in the renamed namespace, and the bag records what the analysis reads there."""
    import roslaunch.config
    path = str(ROOT / "launch" / ("%s.launch" % robot))
    renamed, vet = renamed_config(tmp_path)
    ns = vet.robot(robot).namespace
    config = roslaunch.config.load_config_default(
        [(path, launch_args(robot) + ["vet_config:=%s" % renamed, "namespace:=%s" % ns])], None)
    assert {n.name for n in config.nodes} == ROBOTS[robot]["nodes"]
    assert {n.namespace for n in config.nodes} == {"/%s/" % ns}
    record = set(next(n for n in config.nodes if n.name == "record").args.split())
    topics = Topics.of(vet, asv_pose="/slam/pose")
    analysed = {"auv": {topics.tether["auv"], topics.auv_depth},
                "asv": {topics.tether["asv"], topics.path, topics.asv_pose, topics.asv_detections}}
    assert analysed[robot] <= record
    assert not any(t.startswith("/" + ROBOTS[robot]["ns"].strip("/")) for t in record)


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_a_namespace_other_than_the_configurations_is_refused_before_any_node(robot, tmp_path):
    renamed, _ = renamed_config(tmp_path)
    result = subprocess.run(["roslaunch", "--nodes", str(ROOT / "launch" / ("%s.launch" % robot))]
                            + launch_args(robot) + ["vet_config:=%s" % renamed],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode != 0
    assert "%s.namespace: the launch puts it in %r" % (robot, ROBOTS[robot]["ns"].strip("/")) \
        in result.stdout + result.stderr


def test_the_simulation_puts_each_robot_where_the_configuration_says(tmp_path):
    import roslaunch.config
    renamed, vet = renamed_config(tmp_path)
    path = str(ROOT / "launch" / "sim.launch")
    scenario = ROOT / "config" / "scenarios" / "exp2_perturbation.yaml"
    for config_file, namespaces in ((ROOT / "config" / "vet.yaml", []),
                                    (renamed, ["%s_namespace:=%s" % (r, vet.robot(r).namespace)
                                               for r in ("auv", "asv")])):
        expected = load_config(str(config_file))
        config = roslaunch.config.load_config_default(
            [(path, ["scenario:=%s" % scenario, "fcu:=mavlink", "camera_mode:=render",
                     "vet_config:=%s" % config_file] + namespaces)], None)
        robot_nodes = [n for n in config.nodes if n.name != "physics"]
        assert {n.namespace for n in robot_nodes} == \
            {"/%s/" % expected.robot(r).namespace for r in ("auv", "asv")}
        robot_of = {"/%s/" % expected.robot(r).namespace: r for r in ("auv", "asv")}
        for node in robot_nodes:
            robot = robot_of[node.namespace]
            param = config.params.get("%s%s/robot" % (node.namespace, node.name))
            assert param is None or param.value == robot, node.name
