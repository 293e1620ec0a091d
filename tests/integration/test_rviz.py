"""The shipped rviz view: sim.launch rviz:=true at 1x on a virtual screen (Xvfb); rviz loads
config/caves.rviz, subscribes to the world markers and the cameras, and keeps running."""
import subprocess
import time
from pathlib import Path

import pytest

from caves_experiments.runner import _stop, ros_master

from conftest import ROOT


def free_display() -> int:
    for n in range(90, 200):
        if not Path("/tmp/.X11-unix/X%d" % n).exists() and not Path("/tmp/.X%d-lock" % n).exists():
            return n
    raise RuntimeError("no free X display number")


@pytest.fixture
def rviz_sim(tmp_path):
    display = free_display()
    xvfb = launch = None
    try:
        xvfb = subprocess.Popen(["Xvfb", ":%d" % display, "-screen", "0", "1600x1000x24"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                start_new_session=True)
        deadline = time.monotonic() + 20
        while not Path("/tmp/.X11-unix/X%d" % display).exists():
            assert time.monotonic() < deadline, "Xvfb did not start"
            time.sleep(0.05)
        with ros_master(tmp_path, {"DISPLAY": ":%d" % display,
                                   "XDG_RUNTIME_DIR": str(tmp_path)}) as (env, master):
            try:
                with open(tmp_path / "launch.log", "w") as log:
                    launch = subprocess.Popen(
                        ["roslaunch", str(ROOT / "launch" / "sim.launch"),
                         "scenario:=%s" % (ROOT / "config" / "scenarios" / "exp1_nominal.yaml"),
                         "camera_mode:=render", "real_time:=true", "rviz:=true"],
                        stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
                yield master, tmp_path
            finally:
                _stop(launch)
    finally:
        _stop(xvfb)


def test_rviz_shows_the_world_and_the_cameras(rviz_sim):
    master, logs = rviz_sim
    wanted = {"/sim/markers", "/sim/auv/ground_truth", "/bluerov/camera/image_raw",
              "/mallard/camera/image_raw", "/bluerov/tag_detector/debug_image"}
    deadline = time.monotonic() + 90
    while True:
        _, subscribers, _ = master.getSystemState()
        read = {topic for topic, nodes in subscribers if "/rviz" in nodes}
        physics_up = any("/physics" in nodes for _, nodes in subscribers)
        if wanted <= read and physics_up:    # rviz can be up before the physics has registered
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
