"""The 'no communication' constraint, checked on the running simulation's topic graph: no node of
one robot subscribes to the other robot's topics or to any ground truth."""
import subprocess
import time

import pytest

from caves_experiments.runner import _stop, ros_master

from conftest import ROOT

NAMESPACES = {"/bluerov/": "/mallard/", "/mallard/": "/bluerov/"}
SHARED = {"/clock", "/rosout"}
EXPECTED = {"/bluerov/vet_controller", "/mallard/vet_controller", "/mallard/mission_planner",
            "/bluerov/tag_detector", "/mallard/tag_detector"}


@pytest.fixture
def running_sim(tmp_path):
    with ros_master(tmp_path) as (env, master):
        launch = None
        try:
            with open(tmp_path / "launch.log", "w") as log:
                # render mode, so the detector nodelets are in the graph too; the lawnmower is long
                launch = subprocess.Popen(
                    ["roslaunch", str(ROOT / "launch" / "sim.launch"),
                     "scenario:=%s" % (ROOT / "config" / "scenarios" / "exp3_lawnmower.yaml"),
                     "camera_mode:=render"], stdout=log, stderr=subprocess.STDOUT, env=env,
                    start_new_session=True)
            yield master
        finally:
            _stop(launch)


def subscriptions(master):
    _, subscribers, _ = master.getSystemState()
    by_node = {}
    for topic, nodes in subscribers:
        for node in nodes:
            by_node.setdefault(node, set()).add(topic)
    return by_node


def test_no_robot_reads_the_other_or_the_ground_truth(running_sim):
    deadline = time.monotonic() + 90
    while True:
        by_node = subscriptions(running_sim)
        if EXPECTED <= set(by_node) and "/bluerov/camera/image_raw" in by_node.get(
                "/bluerov/tag_detector", set()) | by_node.get("/bluerov/vision_manager", set()):
            break
        assert time.monotonic() < deadline, "the stacks did not come up: %s" % sorted(by_node)
        time.sleep(0.2)
    checked = 0
    for node, topics in by_node.items():
        for own, other in NAMESPACES.items():
            if node.startswith(own):
                checked += 1
                for topic in topics:
                    assert not topic.startswith(other), "%s reads %s" % (node, topic)
                    assert not topic.startswith("/sim/"), "%s reads ground truth %s" % (node, topic)
                    assert topic.startswith(own) or topic in SHARED, "%s reads %s" % (node, topic)
    assert checked >= len(EXPECTED)
    readers = {n for n, topics in by_node.items() if any(t.startswith("/sim/") for t in topics)}
    assert not readers, readers   # the physics node records its own ground truth
