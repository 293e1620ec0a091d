"""The shipped rviz view: sim.launch rviz:=true at 1x on a virtual screen (Xvfb); rviz loads
config/caves.rviz, subscribes to the world markers and the cameras, and keeps running."""
import os
import subprocess
import time
from pathlib import Path

import pytest
import rosgraph

from caves_sim.runner import _stop, free_port
from conftest import ROOT


def free_display() -> int:
    for n in range(90, 200):
        if not Path("/tmp/.X11-unix/X%d" % n).exists() and not Path("/tmp/.X%d-lock" % n).exists():
            return n
    raise RuntimeError("no free X display number")


@pytest.fixture
def rviz_sim(tmp_path):
    display, port = free_display(), free_port()
    uri = "http://127.0.0.1:%d" % port
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_LOG_DIR=str(tmp_path), ROS_HOME=str(tmp_path),
               DISPLAY=":%d" % display, XDG_RUNTIME_DIR=str(tmp_path))
    procs = []
    try:
        procs.append(subprocess.Popen(["Xvfb", ":%d" % display, "-screen", "0", "1600x1000x24"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True))
        deadline = time.monotonic() + 20
        while not Path("/tmp/.X11-unix/X%d" % display).exists():
            assert time.monotonic() < deadline, "Xvfb did not start"
            time.sleep(0.05)
        procs.append(subprocess.Popen(["roscore", "-p", str(port)], stdout=subprocess.DEVNULL,
                                      stderr=subprocess.STDOUT, env=env, start_new_session=True))
        master = rosgraph.Master("/rviz_test", master_uri=uri)
        while not master.is_online():
            assert time.monotonic() < deadline + 10, "roscore did not start"
            time.sleep(0.05)
        with open(tmp_path / "launch.log", "w") as log:
            procs.append(subprocess.Popen(
                ["roslaunch", str(ROOT / "launch" / "sim.launch"),
                 "scenario:=%s" % (ROOT / "config" / "scenarios" / "exp1_nominal.yaml"),
                 "camera_mode:=render", "real_time:=true", "rviz:=true"],
                stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True))
        yield master, tmp_path
    finally:
        for p in reversed(procs):
            _stop(p)


def test_rviz_shows_the_world_and_the_cameras(rviz_sim):
    master, logs = rviz_sim
    wanted = {"/sim/markers", "/sim/auv/ground_truth", "/bluerov/camera/image_raw",
              "/mallard/camera/image_raw", "/bluerov/tag_detector/debug_image"}
    deadline = time.monotonic() + 90
    while True:
        _, subscribers, _ = master.getSystemState()
        read = {topic for topic, nodes in subscribers if "/rviz" in nodes}
        if wanted <= read:
            break
        assert time.monotonic() < deadline, "rviz reads only %s (log %s)" % (sorted(read), logs)
        time.sleep(0.2)
    # at 1x the world keeps moving while rviz draws it: watched for ten seconds, rviz and the
    # physics stay registered and nothing dies
    watch = time.monotonic() + 10.0
    while time.monotonic() < watch:
        nodes = {n for _, ns in master.getSystemState()[1] for n in ns}
        assert "/rviz" in nodes and "/physics" in nodes
        assert "process has died" not in (logs / "launch.log").read_text()
        time.sleep(0.5)
