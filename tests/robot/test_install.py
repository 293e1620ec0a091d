"""`make install` gives an install space that runs a robot on its own: installed under a temporary
DESTDIR, sourced in an environment with nothing of the source tree or the devel space (only the
venv's interpreter first on PATH, as a robot's Python with pymavlink would be), `roslaunch
caves_bringup auv.launch` brings U up from the installed files, with a video for its camera and a
fake autopilot over UDP."""
import os
import subprocess
from pathlib import Path
from typing import Dict, List

import pytest

from caves_experiments.runner import _stop

from conftest import ROOT, await_true, free_udp_port, node_pid, write_tag_video

# the tests sharing prefix run in one xdist worker (make test: --dist loadgroup)
pytestmark = pytest.mark.xdist_group(__name__)


@pytest.fixture(scope="module")
def prefix(tmp_path_factory) -> Path:
    """The install space, installed by `make install` with DESTDIR (the one catkin configured:
    <workspace>/install, under DESTDIR)."""
    destdir = tmp_path_factory.mktemp("destdir")
    result = subprocess.run(["make", "-s", "install"], cwd=ROOT, capture_output=True, text=True,
                            env=dict(os.environ, DESTDIR=str(destdir)), timeout=900)
    assert result.returncode == 0, result.stdout + result.stderr
    installed = destdir / str(ROOT / "install").lstrip("/")
    assert (installed / "setup.bash").is_file(), result.stdout
    return installed


def installed_env(ros: Dict[str, str]) -> Dict[str, str]:
    """The session master's URI and logs, and nothing else of this process's environment."""
    keep = {k: ros[k] for k in ("ROS_MASTER_URI", "ROS_LOG_DIR", "ROS_HOME")}
    return dict(keep, HOME=os.environ["HOME"], PATH="%s:/usr/bin:/bin" % (ROOT / ".venv" / "bin"))


def in_install(prefix: Path, command: List[str]) -> List[str]:
    return ["bash", "-c", 'source "$0/setup.bash" && exec "$@"', str(prefix)] + command


def run_installed(prefix: Path, ros: Dict[str, str], *command: str) -> str:
    result = subprocess.run(in_install(prefix, list(command)), capture_output=True, text=True,
                            env=installed_env(ros), timeout=120)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_the_install_space_holds_every_package_and_finds_its_files_there(prefix, ros):
    packages = sorted(p.name for p in (ROOT / "src").iterdir() if (p / "package.xml").exists())
    for package in packages:
        found = run_installed(prefix, ros, "rospack", "find", package).strip()
        assert found == str(prefix / "share" / package)
    where = run_installed(prefix, ros, "python3", "-c", (
        "import caves_common.paths as p, caves_analysis.bagio as b, caves_vision.detector as d; "
        "d._library(); print(p.config_file('vet.yaml')); print(b.MSG_DIR); "
        "print(*[m.split()[-1] for m in open('/proc/self/maps') if 'libcaves_vision_c.' in m][:1])"
    ))
    config, msg, library = where.split()
    assert Path(config) == prefix / "share" / "caves_bringup" / "config" / "vet.yaml"
    assert Path(msg) == prefix / "share" / "caves_msgs" / "msg"
    assert Path(library) == prefix / "lib" / "libcaves_vision_c.so"
    files = run_installed(prefix, ros, "roslaunch", "--files", "caves_bringup", "auv.launch")
    assert files.split() and all(f.startswith(str(prefix)) for f in files.split())


def test_roslaunch_caves_bringup_auv_launch_brings_u_up_from_the_install_space(prefix, ros,
                                                                                tmp_path):
    import rospy
    from diagnostic_msgs.msg import DiagnosticArray

    from caves_msgs.msg import TagDetectionArray, TetherState
    video = write_tag_video(tmp_path / "tag0.avi", 0, (320.0, 240.0), 120.0)   # S's tag: id 0
    port = free_udp_port()
    got: Dict[str, list] = {"detections": [], "tether": [], "link": []}

    def on_diagnostics(msg) -> None:
        got["link"] += [s for s in msg.status if s.name.startswith("bluerov/fcu_bridge") and
                        {kv.key: kv.value for kv in s.values}.get("link") == "up"]
    subs = [rospy.Subscriber("/bluerov/tag_detections", TagDetectionArray,
                             lambda m: got["detections"].append(m)),
            rospy.Subscriber("/bluerov/tether_state", TetherState,
                             lambda m: got["tether"].append(m)),
            rospy.Subscriber("/diagnostics", DiagnosticArray, on_diagnostics)]
    fake = launch = None
    try:
        with open(tmp_path / "fake.log", "w") as log:
            fake = subprocess.Popen(in_install(prefix, [
                str(prefix / "lib" / "caves_bridge" / "fake_fcu"), "--url",
                "udpout:127.0.0.1:%d" % port, "--autopilot", "px4_velocity"]), stdout=log,
                stderr=subprocess.STDOUT, env=installed_env(ros), start_new_session=True)
        with open(tmp_path / "launch.log", "w") as log:
            launch = subprocess.Popen(in_install(prefix, [
                "roslaunch", "caves_bringup", "auv.launch", "fcu_url:=udpin:127.0.0.1:%d" % port,
                "camera_device:=%s" % video, "autopilot:=px4_velocity", "record:=false"]),
                stdout=log, stderr=subprocess.STDOUT, env=installed_env(ros),
                start_new_session=True)
        log_path = tmp_path / "launch.log"
        await_true(lambda: any(d.id == 0 for m in got["detections"] for d in m.detections), 60.0,
                   "U's detector to report S's tag from the video", log=log_path)
        await_true(lambda: got["link"], 60.0, "the bridge's FCU link up", log=log_path)
        await_true(lambda: got["tether"], 60.0, "U's tether_state", log=log_path)
        # the nodes are the installed ones: the detector's library and the controller's script
        maps = Path("/proc/%d/maps" % node_pid("/bluerov/vision_manager")).read_text()
        assert str(prefix / "lib" / "libcaves_vision_nodelet.so") in maps
        cmdline = Path("/proc/%d/cmdline" % node_pid("/bluerov/vet_controller")).read_text()
        assert str(prefix / "lib" / "caves_control" / "vet_controller") in cmdline
        assert str(ROOT / "src") not in maps + cmdline
    finally:
        for sub in subs:
            sub.unregister()
        _stop(launch)
        _stop(fake)
