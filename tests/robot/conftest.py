"""The robots' stack tested on one roscore (free port) per pytest session, that is per xdist
worker in make test, with this process as a rospy node (cmd_vel in, telemetry and diagnostics
out, service calls); each test starts its own bridge and fake PX4 on a fresh loopback UDP port."""
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional, Tuple, Union

import pytest

ROOT = Path(__file__).resolve().parents[2]
for package in ("caves_common", "caves_control", "caves_sim", "caves_bridge", "caves_experiments"):
    sys.path.insert(0, str(ROOT / "src" / package / "src"))

from caves_experiments.runner import _stop, free_port, ros_master  # noqa: E402
from caves_experiments.runner import node_pid as runner_node_pid  # noqa: E402


def await_true(condition: Callable[[], object], timeout_s: float,
               what: Union[str, Callable[[], str]], log: Optional[Path] = None):
    """Poll until condition() is truthy; fails naming what was awaited (what() if callable: the
    state at the timeout) and, given the log of what was started, quoting its end (a CI run's
    temporary files are gone when its report is read)."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        assert time.monotonic() < deadline, \
            "timed out after %.1f s waiting for %s%s" % (
                timeout_s, what() if callable(what) else what, log_tail(log))
        time.sleep(0.02)


def log_tail(log: Optional[Path], lines: int = 30) -> str:
    if log is None:
        return ""
    text = log.read_text(errors="replace").splitlines() if log.exists() else ["(no log)"]
    return "\n-- the last lines of %s:\n%s" % (log, "\n".join(text[-lines:]))


def write_tag_video(path: Path, tag_id: int, centre: Tuple[float, float], side: float) -> Path:
    """An MJPG video of 30 frames, 640 x 480: one tag36h11 tag, still, drawn from libapriltag's
    bitmap on a background that changes."""
    import cv2
    import numpy as np
    sys.path.insert(0, str(ROOT / "src" / "caves_vision" / "python"))
    from caves_common.frames import image_square
    from caves_vision.tag_image import draw_tag
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (640, 480))
    assert writer.isOpened()
    for k in range(30):
        frame = np.full((480, 640), 90 + k, np.uint8)
        draw_tag(frame, tag_id, image_square(*centre, side))
        writer.write(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
    writer.release()
    return path


def node_pid(name: str) -> int:
    """The pid of a running node on the session's master, asked of the node itself."""
    import rosgraph
    return runner_node_pid(rosgraph.Master("/robot_tests"), name)


def free_udp_port() -> int:
    return free_port(socket.SOCK_DGRAM)


@pytest.fixture(scope="session")
def ros(tmp_path_factory):
    """The session's master, and rospy initialised on it in this process."""
    logs = tmp_path_factory.mktemp("ros")
    with ros_master(logs) as (env, master):
        os.environ.update({k: env[k] for k in ("ROS_MASTER_URI", "ROS_LOG_DIR", "ROS_HOME")})
        import rospy
        rospy.init_node("robot_tests", disable_signals=True)
        yield env
        rospy.signal_shutdown("tests done")


class FakeRecord:
    """What the fake PX4 received and did, from its JSON lines record."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def events(self, kind: str) -> List[Dict]:
        if not self.path.exists():
            return []
        found = []
        for line in self.path.read_text().splitlines():
            try:
                event = json.loads(line)
            except ValueError:   # the line the fake is writing now
                continue
            if event["event"] == kind:
                found.append(event)
        return found

    def last(self, kind: str) -> Optional[Dict]:
        found = self.events(kind)
        return found[-1] if found else None


class Rig:
    """One bridge (roslaunch launch/bridge.launch) and one fake PX4 process on a fresh UDP port."""

    def __init__(self, env: Dict[str, str], tmp: Path, fake_args=(), bridge_config: str = "",
                 fcu_url: str = "", fake: bool = True, autopilot: str = "px4_velocity",
                 fake_autopilot: str = "") -> None:
        """With fcu_url the bridge uses that link and no fake is started; with fake=False the
        fake is started later, by start_fake(). The bridge flies `autopilot`, the fake is
        `fake_autopilot` (default: the same); ardurover is S's (namespace mallard)."""
        import rospy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Twist
        from sensor_msgs.msg import Imu

        from caves_msgs.msg import Depth
        self.tmp, self.env = tmp, env
        self.autopilot, self.fake_autopilot = autopilot, fake_autopilot or autopilot
        self.robot = "asv" if autopilot == "ardurover" else "auv"
        self.ns = "/mallard/" if self.robot == "asv" else "/bluerov/"
        self.port = free_udp_port()
        self.record = FakeRecord(tmp / "fake.jsonl")
        self.fake_args = list(fake_args)
        self.fake = self.bridge = None
        self.latest: Dict[str, object] = {}
        self.cmd_pub = rospy.Publisher(self.ns + "cmd_vel", Twist, queue_size=10)
        self.subs = [rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diag),
                     rospy.Subscriber(self.ns + "depth", Depth, self._store, "depth"),
                     rospy.Subscriber(self.ns + "imu/data", Imu, self._store, "imu")]
        self.diagnostics: List = []
        self._command: Optional[tuple] = None
        self._stop_commanding = threading.Event()
        self._commander = threading.Thread(target=self._command_loop, daemon=True)
        self._commander.start()
        if not fcu_url and fake:
            self.start_fake()
        args = ["roslaunch", str(ROOT / "launch" / "bridge.launch"), "robot:=%s" % self.robot,
                "namespace:=%s" % self.ns.strip("/"), "autopilot:=%s" % autopilot,
                "fcu_url:=%s" % (fcu_url or "udpin:127.0.0.1:%d" % self.port)]
        if bridge_config:
            args.append("bridge_config:=%s" % bridge_config)
        with open(tmp / "bridge.log", "w") as log:
            self.bridge = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=env,
                                           start_new_session=True)

    def start_fake(self) -> None:
        with open(self.tmp / "fake.log", "a") as log:
            self.fake = subprocess.Popen(
                [str(ROOT / "devel" / "lib" / "caves_bridge" / "fake_fcu"), "--url",
                 "udpout:127.0.0.1:%d" % self.port, "--record", str(self.record.path),
                 "--autopilot", self.fake_autopilot]
                + self.fake_args, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            if status.name.startswith(self.ns.lstrip("/") + "fcu_bridge"):
                self.diagnostics.append((time.monotonic(), status.level, status.message,
                                         {kv.key: kv.value for kv in status.values}))

    def _store(self, msg, key: str) -> None:
        self.latest[key] = msg

    def diagnostic(self) -> Optional[tuple]:
        return self.diagnostics[-1] if self.diagnostics else None

    def link(self) -> dict:
        """The last diagnostics' values of the FCU link; {} before the bridge's first."""
        diag = self.diagnostic()
        return diag[3] if diag else {}

    def await_link(self, timeout_s: float = 20.0) -> None:
        await_true(lambda: self.link().get("link") == "up", timeout_s,
                   "the bridge's diagnostics to report the FCU link up",
                   log=self.tmp / "bridge.log")

    def command(self, linear=(0.0, 0.0, 0.0), angular=(0.0, 0.0, 0.0)) -> None:
        """Publish this cmd_vel at 20 Hz from now on (None: stop publishing)."""
        self._command = (tuple(linear), tuple(angular))

    def stop_commanding(self) -> None:
        self._command = None

    def _command_loop(self) -> None:
        from geometry_msgs.msg import Twist
        while not self._stop_commanding.is_set():
            if self._command is not None:
                msg = Twist()
                (msg.linear.x, msg.linear.y, msg.linear.z), (msg.angular.x, msg.angular.y,
                                                            msg.angular.z) = self._command
                self.cmd_pub.publish(msg)
            time.sleep(0.05)

    def call(self, service: str):
        import rospy
        from std_srvs.srv import Trigger
        rospy.wait_for_service(self.ns + service, 20.0)
        return rospy.ServiceProxy(self.ns + service, Trigger)()

    def await_setpoint(self, predicate: Callable[[Dict], bool], what: str, timeout_s: float = 5.0,
                       after: float = -math.inf) -> Dict:
        return await_true(lambda: next((e for e in reversed(self.record.events("setpoint"))
                                        if e["t"] > after and predicate(e)), None), timeout_s, what)

    def close(self) -> None:
        self._stop_commanding.set()
        self._commander.join(2.0)
        for sub in self.subs:
            sub.unregister()
        self.cmd_pub.unregister()
        if self.fake is not None and self.fake.poll() is None:
            os.killpg(self.fake.pid, signal.SIGCONT)
        _stop(self.bridge)
        _stop(self.fake)


@pytest.fixture
def rig_factory(ros, tmp_path):
    rigs = []

    def make(**kwargs) -> Rig:
        rigs.append(Rig(ros, tmp_path, **kwargs))
        return rigs[-1]

    yield make
    for rig in rigs:
        rig.close()


@pytest.fixture
def rig(rig_factory) -> Rig:
    rig = rig_factory()
    rig.await_link()
    return rig


def pytest_configure(config):
    # rospy's own (Debian 12): threading's notifyAll is deprecated since Python 3.10
    config.addinivalue_line("filterwarnings",
                            "ignore:notifyAll\\(\\) is deprecated:DeprecationWarning")
