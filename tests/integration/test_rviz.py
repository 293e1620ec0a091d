"""The shipped rviz view: sim.launch rviz:=true at 1x on a virtual screen (Xvfb); rviz loads
config/caves.rviz, subscribes to the world markers and the cameras, and keeps running.

rviz 1.14 on Mesa's software renderer (llvmpipe, Mesa 22.3 with LLVM 15) now and then crashes
while it starts: glibc's heap checks abort it ("corrupted size vs. prev_size", "free(): invalid
next size"; exit code -6) or it segfaults (-11). Seen in 4 of the 12 fresh-clone runs of make
test whose logs were read (2026-12-16/17) and twice in a row in CI (2026-12-17), never in 35 runs
of this test alone nor in 42 starts of the view on 2026-12-17 (cold and warm shader caches, beside
the murky nodelet run CI had beside it, beside valgrind), nor in 75 starts of rviz alone. The
backtraces so far are all in rviz's main thread, inside Mesa (swrast_dri.so): free() aborting
under rviz::ImageDisplay::update; LLVM's FoldingSet faulting while llvmpipe compiles a shader in
Ogre's buffer swap (VisualizationManager::onUpdate); a stack overwritten with 0x20s. All came
before the physics sent its first frame. ros2/rviz#1800 mends one such crash (an image panel
drawn at size 0); ROS 1's rviz has no such guard. sim.launch therefore respawns rviz: this test
lets up to MAX_START_CRASHES such crashes happen while rviz starts (until the live rviz reads
every topic of the view and the physics has begun its frames), keeps each backtrace (from its
core file) in the logs and shows it as a warning; any death once the world moves, more crashes,
or another node's death fails."""
import contextlib
import os
import re
import resource
import signal
import subprocess
import time
import warnings
from pathlib import Path
from typing import Iterator, List, Optional, Tuple

import pytest

from caves_experiments.runner import RunError, _stop, node_pid, ros_master

from conftest import ROOT

WANTED = {"/sim/markers", "/sim/auv/ground_truth", "/bluerov/camera/image_raw",
          "/mallard/camera/image_raw", "/bluerov/tag_detector/debug_image"}
DIED = re.compile(r"\[([\w/.-]+)\] process has died \[pid \d+, exit code (-?\d+)")
# the physics node's line as it begins its frames (caves_sim.ros.physics_node, PhysicsNode._run)
FRAMES_BEGIN = re.compile(r"physics: .+ cameras, \d+ frames")
CRASHES = {"-6": "SIGABRT", "-11": "SIGSEGV"}
STARTED = re.compile(r"process\[rviz-\d+\]: started with pid \[(\d+)\]")
MAX_START_CRASHES = 5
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


def take_core(logs: Path, crash: int) -> Optional[Path]:
    """The crashed rviz's core file (in ROS_HOME, the nodes' working directory, if the kernel's
    core_pattern names a file), moved aside before the respawned rviz can write its own."""
    cores = [core for core in logs.glob("core*") if not core.name.startswith("core.crash")]
    if not cores:
        return None
    kept = logs / ("core.crash%d" % crash)
    cores[0].rename(kept)
    return kept


def keep_backtrace(logs: Path, signal_name: str, core: Optional[Path], crash: int) -> None:
    """The crashed rviz's backtrace from its core file, into the logs and a warning (the core
    itself is removed: hundreds of MB)."""
    if core is None:
        warnings.warn("rviz crashed while starting (%s); no core file in %s" % (signal_name, logs))
        return
    # the crashed thread's stack first (a core's current thread; 60 frames: Mesa's own fill 20
    # before the caller in rviz), then every thread's top
    trace = subprocess.run(["gdb", "-batch", "-ex", "bt 60", "-ex", "thread apply all bt 12",
                            str(RVIZ), str(core)],
                           capture_output=True, text=True, timeout=120).stdout
    core.unlink()
    kept = logs / ("rviz-backtrace-%d.txt" % crash)
    kept.write_text(trace)
    crashed = trace.split("\nThread ")[0]
    frames = [line for line in crashed.splitlines() if line.startswith("#")]
    warnings.warn("rviz crashed while starting (%s); backtrace in %s:\n%s"
                  % (signal_name, kept, "\n".join(frames)))


def frames_begun(logs: Path) -> bool:
    return FRAMES_BEGIN.search((logs / "launch.log").read_text()) is not None


def rviz_pids(logs: Path) -> List[int]:
    """Every rviz roslaunch started, in order (a respawn starts another)."""
    return [int(pid) for pid in STARTED.findall((logs / "launch.log").read_text())]


def registered_rviz_is_live(master, logs: Path) -> bool:
    """The node the master lists as /rviz answers with the pid of the rviz roslaunch started last
    (after a crash the master keeps the dead one's registrations until the new one registers)."""
    started = rviz_pids(logs)
    try:
        return bool(started) and node_pid(master, "/rviz") == started[-1]
    except RunError:
        return False


def up(master, logs: Path) -> bool:
    _, subscribers, _ = master.getSystemState()
    read = {topic for topic, nodes in subscribers if "/rviz" in nodes}
    physics_up = any("/physics" in nodes for _, nodes in subscribers)
    # rviz can be up before the physics has registered, and the physics waits for the robots'
    # stacks before its first frame
    return (WANTED <= read and physics_up and frames_begun(logs)
            and registered_rviz_is_live(master, logs))


def shown(master, logs: Path) -> int:
    """The number of rviz's start-up crashes (each respawned, its backtrace kept) once the live
    rviz reads every topic of the view, the physics has begun its frames and nothing has died for
    ten seconds after. Fails on another node's death, a death once the world moves, or more than
    MAX_START_CRASHES crashes."""
    deadline = time.monotonic() + 150
    crashes = 0
    while not up(master, logs):
        died = deaths(logs)
        assert all(name.startswith("rviz-") and code in CRASHES for name, code in died), \
            "died while starting: %s (log %s)" % (died, logs)
        assert len(died) <= MAX_START_CRASHES, \
            "rviz crashed %d times while starting (log %s)" % (len(died), logs)
        for n, (_, code) in enumerate(died[crashes:], crashes + 1):
            keep_backtrace(logs, CRASHES[code], take_core(logs, n), n)
        crashes = len(died)
        assert time.monotonic() < deadline, "rviz is not up: %s (log %s)" % (
            sorted(topic for topic, nodes in master.getSystemState()[1] if "/rviz" in nodes), logs)
        time.sleep(0.2)
    # at 1x the world keeps moving while rviz draws it: watched for ten seconds, the live rviz
    # and the physics stay registered and nothing dies
    watch = time.monotonic() + 10.0
    while time.monotonic() < watch:
        nodes = {n for _, ns in master.getSystemState()[1] for n in ns}
        assert "/rviz" in nodes and "/physics" in nodes
        assert len(deaths(logs)) == crashes, "died while shown: %s (log %s)" % (deaths(logs), logs)
        time.sleep(0.5)
    assert registered_rviz_is_live(master, logs)
    return crashes


def test_rviz_shows_the_world_and_the_cameras(tmp_path):
    with rviz_sim(tmp_path) as (master, logs):
        shown(master, logs)


def test_an_rviz_that_crashes_while_starting_comes_back(tmp_path):
    """sim.launch's respawn, and this module's handling of a start-up crash: the first rviz is
    killed with SIGSEGV as it starts (the kernel dumps its core as for a real fault)."""
    with rviz_sim(tmp_path) as (master, logs):
        deadline = time.monotonic() + 60
        while not rviz_pids(logs):
            assert time.monotonic() < deadline, "rviz did not start (log %s)" % logs
            time.sleep(0.1)
        os.kill(rviz_pids(logs)[0], signal.SIGSEGV)
        with pytest.warns(UserWarning, match=r"rviz crashed while starting \(SIGSEGV\)"):
            crashes = shown(master, logs)
        assert crashes >= 1
        assert "Program terminated with signal SIGSEGV" in (
            logs / "rviz-backtrace-1.txt").read_text()
        assert len(rviz_pids(logs)) == crashes + 1
