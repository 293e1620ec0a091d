"""The shipped rviz view: sim.launch rviz:=true at 1x on a virtual screen (Xvfb); rviz loads
config/caves.rviz, subscribes to the world markers and the cameras, and keeps running.

rviz 1.14 on Mesa's software renderer (llvmpipe) now and then crashes while it starts: glibc's
heap checks abort it ("corrupted size vs. prev_size", "free(): invalid next size"; exit code -6),
or it segfaults (-11). Seen in 4 of the 12 fresh-clone runs of make test whose logs were read
(2026-12-16/17) and once in a start right after a killed one; never in 35 runs of this test alone
(10 beside a loaded make test, 6 beside three busy processes) nor in 75 starts of rviz alone
(idle, loaded, each on a fresh Xvfb). The two backtraces so far (2026-12-17): free() aborting
inside Mesa (swrast_dri.so), one under rviz::ImageDisplay::update (the other's stack was cut
short), both before the physics sent its first frame, so with no image to show; ros2/rviz#1800
mends such a crash (an image panel rendered while its size is 0), ROS 1's rviz has no such
guard. Such a crash while rviz starts (until it reads every topic of the view and the physics
has begun its frames), and only it, gets one fresh start, and its backtrace (from the core file)
is kept in the test's logs and shown as a warning; any death once the world moves, a second
crash, or another node's death fails."""
import contextlib
import re
import resource
import subprocess
import time
import warnings
from pathlib import Path
from typing import Iterator, Optional, Tuple

from caves_experiments.runner import _stop, ros_master

from conftest import ROOT

WANTED = {"/sim/markers", "/sim/auv/ground_truth", "/bluerov/camera/image_raw",
          "/mallard/camera/image_raw", "/bluerov/tag_detector/debug_image"}
DIED = re.compile(r"\[([\w/.-]+)\] process has died \[pid \d+, exit code (-?\d+)")
# the physics node's line as it begins its frames (caves_sim.ros.physics_node, PhysicsNode._run)
FRAMES_BEGIN = re.compile(r"physics: .+ cameras, \d+ frames")
CRASHES = {"-6": "SIGABRT", "-11": "SIGSEGV"}
RVIZ = Path("/usr/lib/rviz/rviz")   # the binary behind /usr/bin/rviz (Debian's ros-rviz)


def dump_cores() -> None:
    """In the launched processes: core files up to the hard limit (written to ROS_HOME, the
    nodes' working directory)."""
    _, hard = resource.getrlimit(resource.RLIMIT_CORE)
    resource.setrlimit(resource.RLIMIT_CORE, (hard, hard))


def free_display() -> int:
    for n in range(90, 200):
        if not Path("/tmp/.X11-unix/X%d" % n).exists() and not Path("/tmp/.X%d-lock" % n).exists():
            return n
    raise RuntimeError("no free X display number")


@contextlib.contextmanager
def rviz_sim(tmp_path: Path) -> Iterator[Tuple[object, Path]]:
    tmp_path.mkdir(parents=True, exist_ok=True)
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
                        stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True,
                        preexec_fn=dump_cores)
                yield master, tmp_path
            finally:
                _stop(launch)
    finally:
        _stop(xvfb)


def deaths(logs: Path):
    return DIED.findall((logs / "launch.log").read_text())


def keep_backtrace(logs: Path, signal: str) -> None:
    """The crashed rviz's backtrace from its core file, into the logs and a warning (the core
    itself is removed: hundreds of MB)."""
    cores = sorted(logs.glob("core*"))
    if not cores:
        warnings.warn("rviz crashed while starting (%s); no core file in %s" % (signal, logs))
        return
    # the crashed thread's stack first (a core's current thread; 60 frames: Mesa's own fill 20
    # before the caller in rviz), then every thread's top
    trace = subprocess.run(["gdb", "-batch", "-ex", "bt 60", "-ex", "thread apply all bt 12",
                            str(RVIZ), str(cores[0])],
                           capture_output=True, text=True, timeout=120).stdout
    for core in cores:
        core.unlink()
    (logs / "rviz-backtrace.txt").write_text(trace)
    crashed = trace.split("\nThread ")[0]
    frames = [line for line in crashed.splitlines() if line.startswith("#")]
    warnings.warn("rviz crashed while starting (%s); backtrace in %s:\n%s"
                  % (signal, logs / "rviz-backtrace.txt", "\n".join(frames)))


def frames_begun(logs: Path) -> bool:
    return FRAMES_BEGIN.search((logs / "launch.log").read_text()) is not None


def shown(master, logs: Path) -> Optional[str]:
    """None once rviz reads every topic of the view, the physics has begun its frames and rviz
    has kept running for ten seconds after; 'start-up crash' if rviz crashed before the frames
    began and nothing else died. Fails otherwise."""
    deadline = time.monotonic() + 90
    while True:
        died = deaths(logs)
        if died:
            assert len(died) == 1 and died[0][0].startswith("rviz-") and died[0][1] in CRASHES, \
                "died while starting: %s (log %s)" % (died, logs)
            keep_backtrace(logs, CRASHES[died[0][1]])
            return "start-up crash"
        _, subscribers, _ = master.getSystemState()
        read = {topic for topic, nodes in subscribers if "/rviz" in nodes}
        physics_up = any("/physics" in nodes for _, nodes in subscribers)
        # rviz can be up before the physics has registered, and the physics waits for the
        # robots' stacks before its first frame
        if WANTED <= read and physics_up and frames_begun(logs):
            break
        assert time.monotonic() < deadline, "rviz reads only %s (log %s)" % (sorted(read), logs)
        time.sleep(0.2)
    # at 1x the world keeps moving while rviz draws it: watched for ten seconds, rviz and the
    # physics stay registered and nothing dies
    watch = time.monotonic() + 10.0
    while time.monotonic() < watch:
        nodes = {n for _, ns in master.getSystemState()[1] for n in ns}
        assert "/rviz" in nodes and "/physics" in nodes
        assert not deaths(logs), "died while shown: %s (log %s)" % (deaths(logs), logs)
        time.sleep(0.5)
    return None


def test_rviz_shows_the_world_and_the_cameras(tmp_path):
    for attempt in ("first", "again"):
        with rviz_sim(tmp_path / attempt) as (master, logs):
            if shown(master, logs) is None:
                return
    raise AssertionError("rviz crashed while starting, twice (logs %s)" % tmp_path)
