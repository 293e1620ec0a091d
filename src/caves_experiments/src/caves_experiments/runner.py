"""./caves run: one scenario on its own ROS master, headless, recorded and measured.

Starts roscore on a free port, roslaunches launch/sim.launch on it (the physics node and both
robots' stacks), records DIR/run.bag, checks that the bag holds every frame of every analysed
topic (and otherwise exits non-zero naming the topic, the missing frames and the first gap, with
no metrics.json), writes DIR/metrics.json from the bag (caves_analysis) and stops every process it
started, also on failure, Ctrl-C, SIGTERM or SIGHUP. Logs go to DIR/logs/.

A run that does not finish leaves no metrics.json and no run.bag: its bag, closed (reindexed if
a node was killed), is DIR/run.partial.bag. Only one run at a time may use a DIR (a lock file,
DIR/.lock); a second one is refused naming the first one's pid.
"""
import argparse
import fcntl
import http.client
import json
import os
import signal
import socket
import subprocess
import sys
import time
import xmlrpc.client
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, Dict, Iterator, Optional, Sequence, Set, Tuple
from xml.parsers.expat import ExpatError

import numpy as np
import rosgraph

from caves_analysis.analysis import analysis_of
from caves_analysis.bagio import BagError
from caves_analysis.metrics import MetricParams, metrics_of
from caves_analysis.pairing import check_frames
from caves_analysis.run_data import RunData, Topics
from caves_common.config import ROBOTS, VetConfig, load_config
from caves_common.files import write_atomically
from caves_common.paths import config_file, launch_file
from caves_common.validation import ConfigError
from caves_control.controller import CONTROLLERS
from caves_sim.scenario import Scenario, load_scenario
from caves_sim.sim_config import load_sim_config
from caves_sim.water_reach import warn_of_water
from caves_sim.world import check_in_tank

ROOT = Path(__file__).resolve().parents[4]   # the workspace: out/ for the demo


class RunError(RuntimeError):
    pass


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised in the main thread so that every finally stops what it
    started (as for Ctrl-C); ``signum`` gives the exit status 128 + signum."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def stopped_by(stop: KeyboardInterrupt) -> int:
    """The signal an interruption came from: Terminated's, else Ctrl-C's SIGINT."""
    return stop.signum if isinstance(stop, Terminated) else signal.SIGINT


@contextmanager
def terminating_signals() -> Iterator[None]:
    """SIGTERM and SIGHUP raise Terminated once; a second signal while cleaning up is ignored,
    so the cleanup itself is never cut short."""
    raised: list = []

    def handler(signum, _frame) -> None:
        if not raised:
            raised.append(signum)
            raise Terminated(signum)

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def prepare_out(out: Path, what: str = "--out") -> Path:
    """The output directory, made if needed; a file, or a directory that cannot be written, is a
    RunError in one line."""
    if out.exists() and not out.is_dir():
        raise RunError("%s %s is a file, not a directory" % (what, out))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise RunError("%s %s cannot be created: %s" % (what, out, error.strerror or error))
    if not os.access(out, os.W_OK | os.X_OK):
        raise RunError("%s %s is not writable" % (what, out))
    return out


@contextmanager
def exclusive(out: Path) -> Iterator[None]:
    """Hold DIR/.lock for the run: a second run on the same DIR is refused, not mixed in (two
    used to die with a BagError traceback each, both runs lost)."""
    path = out / ".lock"
    stream: IO[str] = open(path, "a+")
    try:
        try:
            fcntl.flock(stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            stream.seek(0)
            holder = stream.read().strip() or "unknown"
            raise RunError("%s is in use by another run (pid %s): choose another --out"
                           % (out, holder)) from None
        stream.seek(0)
        stream.truncate()
        stream.write("%d\n" % os.getpid())
        stream.flush()
        yield
    finally:
        stream.close()


def keep_partial_bag(bag: Path) -> Optional[Path]:
    """The bag of a run that did not finish, closed and renamed run.partial.bag so that it never
    passes for a whole run's; reindexed if a killed node left it unindexed. None if no bag."""
    if not bag.exists():
        return None
    import rosbag
    try:
        rosbag.Bag(str(bag)).close()
    except rosbag.ROSBagUnindexedException:
        with rosbag.Bag(str(bag), "a", allow_unindexed=True) as damaged:
            for _ in damaged.reindex():
                pass
    except (rosbag.ROSBagException, OSError, ValueError):
        pass   # unreadable: kept as it is, named partial all the same
    partial = bag.with_name("run.partial.bag")
    os.replace(bag, partial)
    return partial


def free_port(kind: int = socket.SOCK_STREAM) -> int:
    """A free loopback port, TCP (the master) or UDP (socket.SOCK_DGRAM: MAVLink)."""
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _proc_stat(pid: int) -> Optional[Tuple[int, str]]:
    """(parent pid, start time) of a live process, from /proc/PID/stat; None if it is gone."""
    try:
        stat = Path("/proc/%d/stat" % pid).read_text()
    except OSError:
        return None
    fields = stat[stat.rindex(")") + 2:].split()
    return int(fields[1]), fields[19]


def descendants(pid: int) -> Dict[int, str]:
    """Every live process below pid, with its start time (so that a pid reused later is never
    mistaken for it), whatever session or group it put itself in."""
    children: Dict[int, Set[int]] = {}
    started: Dict[int, str] = {}
    for entry in Path("/proc").iterdir():
        stat = _proc_stat(int(entry.name)) if entry.name.isdigit() else None
        if stat is not None:
            children.setdefault(stat[0], set()).add(int(entry.name))
            started[int(entry.name)] = stat[1]
    found: Dict[int, str] = {}
    todo = [pid]
    while todo:
        for child in children.get(todo.pop(), ()):
            if child not in found:
                found[child] = started[child]
                todo.append(child)
    return found


def node_pid(master: rosgraph.Master, name: str) -> int:
    """The pid of a registered node, asked of the node itself (its slave API's getPid); RunError
    if the master does not know it or the node does not answer (a dead node's registration)."""
    try:
        answer: Any = xmlrpc.client.ServerProxy(master.lookupNode(name)).getPid(master.caller_id)
        code, _, pid = answer
    except (rosgraph.MasterError, OSError, xmlrpc.client.Error, http.client.HTTPException,
            ExpatError) as e:
        raise RunError("cannot ask %s for its pid: %s" % (name, e))
    if code != 1:
        raise RunError("%s did not give its pid" % name)
    return int(pid)


def _stop(process: Optional[subprocess.Popen], grace_s: float = 10.0) -> None:
    """SIGINT to the process group (roslaunch and rosbag close cleanly), then SIGTERM, SIGKILL;
    then SIGKILL to any descendant still alive (roslaunch puts each node in a group of its own,
    and a node it could not stop in time would outlive it)."""
    if process is None:
        return
    below = descendants(process.pid) if process.poll() is None else {}
    for sig, wait in ((signal.SIGINT, grace_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
        if process.poll() is not None:
            break
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            break
        try:
            process.wait(wait)
            break
        except subprocess.TimeoutExpired:
            continue
    for pid, start in below.items():
        stat = _proc_stat(pid)
        if stat is not None and stat[1] == start:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def _port_taken(port: int) -> bool:
    """Whether some process holds the loopback TCP port."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("127.0.0.1", port))
            return False
        except OSError:
            return True


def _own_master_up(roscore: subprocess.Popen, master: rosgraph.Master, port: int,
                   logs: Path) -> bool:
    """Waits until this roscore's master is up with its rosout registered (a roscore can bring
    its master online and then exit, e.g. on a package found twice, and a node would wait for it
    for ever). False if the port turned out to be another's: taken between free_port and
    roscore's bind by another master or by a node's XML-RPC server."""
    deadline = time.monotonic() + 30.0
    while True:
        try:
            master.lookupNode("/rosout")
            return master.getPid() in descendants(roscore.pid)
        except (xmlrpc.client.Error, http.client.HTTPException, ExpatError):
            return False   # another server answers there (a node's XML-RPC server: a Fault)
        except (OSError, rosgraph.MasterException):   # not up yet, or rosout not registered
            pass
        if roscore.poll() is not None and _port_taken(port):
            return False
        if roscore.poll() is not None or time.monotonic() > deadline:
            raise RunError("roscore did not start on port %d (log: %s)"
                           % (port, logs / "roscore.log"))
        time.sleep(0.05)


@contextmanager
def ros_master(logs: Path, extra_env: Optional[Dict[str, str]] = None
               ) -> Iterator[Tuple[Dict[str, str], rosgraph.Master]]:
    """roscore on a free port, logging into logs/: yields the environment for processes that
    use it and a client of it; stops it on leaving, also on failure. A port that another master
    or node took first (runs and test workers start them side by side) is left for a fresh one."""
    roscore = None
    try:
        for _ in range(3):
            port = free_port()
            uri = "http://127.0.0.1:%d" % port
            env = dict(os.environ, ROS_MASTER_URI=uri, ROS_LOG_DIR=str(logs), ROS_HOME=str(logs),
                       **(extra_env or {}))
            with open(logs / "roscore.log", "w") as log:
                roscore = subprocess.Popen(["roscore", "-p", str(port)], stdout=log,
                                           stderr=subprocess.STDOUT, env=env,
                                           start_new_session=True)
            master = rosgraph.Master("/caves_run", master_uri=uri)
            if _own_master_up(roscore, master, port, logs):
                break
            _stop(roscore)
            roscore = None
        else:
            raise RunError("every port tried for roscore was another master's (log: %s)"
                           % (logs / "roscore.log"))
        yield env, master
    finally:
        _stop(roscore)


def simulate(env: Dict[str, str], master: rosgraph.Master, logs: Path, args: Sequence[str],
             limit_s: float) -> Dict:
    """roslaunch launch/sim.launch with args on the master until it ends: the physics node's
    /sim/result. Stops the launch on any failure."""
    launch = None
    try:
        with open(logs / "launch.log", "w") as log:
            command = ["roslaunch", str(launch_file("sim.launch"))] + list(args)
            launch = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env,
                                      start_new_session=True)
        try:
            launch.wait(limit_s)
        except subprocess.TimeoutExpired:
            raise RunError("the simulation did not finish within %.0f s (log: %s)"
                           % (limit_s, logs / "launch.log"))
        result = master.getParam("/sim/result") if master.hasParam("/sim/result") else None
        if result is None:
            raise RunError("the simulation failed before the end (log: %s)" % (logs / "launch.log"))
        return result
    finally:
        _stop(launch)


def verify_frames(run_data: RunData, topics: Topics, bag: Path, frames: int, rate_hz: float
                  ) -> None:
    """Every analysed topic has exactly one message per camera frame, or RunError."""
    bad = [c for c in (check_frames(topic, run_data.stamps.get(topic, np.zeros(0)), frames, rate_hz)
                       for topic in topics.per_frame) if not c.complete]
    if bad:
        raise RunError("%s is incomplete, no metrics written: %s"
                       % (bag, "; ".join(c.describe() for c in bad)))


def run(scenario_path: Path, controller: str, out: Path, camera_mode: str = "",
        real_time: bool = False, figures_title: Optional[str] = None, fcu: str = "ros",
        vet_config: Path = config_file("vet.yaml"), water: str = "",
        autopilots: Optional[Dict[str, str]] = None) -> Dict:
    """One scenario run; metrics.json from its bag. With ``figures_title`` the bag's full analysis
    (figures and PnP reconstruction, caves_analysis.analysis) comes with it, from the same reading.
    With fcu="mavlink" the robots fly through their bridges and fake autopilots, in real time,
    of the ``autopilots`` profiles ({robot: profile}; px4_velocity for a robot not given).
    ``water``: a preset of config/sim.yaml instead of the scenario's."""
    scenario = load_scenario(str(scenario_path))   # refuses a bad file before anything starts
    sim = load_sim_config(str(config_file("sim.yaml")))
    check_in_tank(scenario, sim)
    chosen = sim.water(water or scenario.water)
    config = load_config(str(vet_config))
    warn_of_water(config, sim, chosen)
    with exclusive(prepare_out(out)):
        return _locked_run(scenario_path, scenario, config, controller, out, camera_mode,
                           real_time, figures_title, fcu, vet_config, water, chosen.name,
                           {r: (autopilots or {}).get(r, "px4_velocity") for r in ROBOTS})


def _locked_run(scenario_path: Path, scenario: Scenario, config: VetConfig, controller: str,
                out: Path, camera_mode: str, real_time: bool, figures_title: Optional[str],
                fcu: str, vet_config: Path, water: str, water_name: str,
                autopilots: Dict[str, str]) -> Dict:
    """run() once its inputs are valid and it holds out/.lock."""
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    bag = out / "run.bag"
    for stale in (bag, out / "run.partial.bag", out / "metrics.json"):
        if stale.exists():
            stale.unlink()
    mode = camera_mode or scenario.camera_mode
    started = time.monotonic()
    args = ["scenario:=%s" % scenario_path.resolve(), "controller:=%s" % controller,
            "camera_mode:=%s" % mode, "bag:=%s" % bag.resolve(),
            "real_time:=%s" % ("true" if real_time else "false"), "fcu:=%s" % fcu,
            "vet_config:=%s" % Path(vet_config).resolve(), "water:=%s" % water]
    args += ["%s_namespace:=%s" % (r, config.robot(r).namespace) for r in ROBOTS]
    if fcu == "mavlink":
        real_time = True
        args += ["auv_fcu_port:=%d" % free_port(socket.SOCK_DGRAM),
                 "asv_fcu_port:=%d" % free_port(socket.SOCK_DGRAM)]
        args += ["%s_autopilot:=%s" % (r, autopilots[r]) for r in ROBOTS]
    finished = False
    try:
        with ros_master(logs) as (env, master):
            result = simulate(env, master, logs, args,
                              scenario.duration * (1.5 if real_time else 1.0) + 300.0)
        metrics = _measured(bag, logs, config, scenario, result, out, figures_title)
        finished = True
    finally:
        if not finished:
            keep_partial_bag(bag)
    metrics.update({
        "scenario": scenario.name, "controller": controller, "camera_mode": mode,
        "water": water_name,
        "wall_time_s": result["wall_time_s"],
        "real_time_factor": metrics["sim_time_s"] / max(result["wall_time_s"], 1e-9),
        "run_wall_time_s": time.monotonic() - started,
        "unanswered_frames": result["unanswered_frames"], "fcu": fcu,
    })
    for key in ("fcu_inactive_frames", "fcu_ignored_setpoints", "autopilots"):
        if key in result:
            metrics[key] = result[key]
    write_atomically(out / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    return metrics


def _measured(bag: Path, logs: Path, config: VetConfig, scenario: Scenario, result: Dict,
              out: Path, figures_title: Optional[str]) -> Dict:
    """The metrics (and with a title the full analysis) of a finished simulation's bag, once it
    holds every frame of every analysed topic; RunError otherwise."""
    if not bag.exists():
        raise RunError("no bag was recorded (log: %s)" % (logs / "launch.log"))
    topics = Topics.of(config)
    run_data = RunData.load(bag, topics)
    verify_frames(run_data, topics, bag, result["frames"], result["camera_rate_hz"])
    if figures_title is None:
        return metrics_of(run_data, MetricParams.of(config, scenario.break_distance_m))
    return analysis_of(run_data, out, config, scenario.break_distance_m, figures_title)


def parser() -> argparse.ArgumentParser:
    cli = argparse.ArgumentParser(prog="caves run", description=__doc__.splitlines()[0])
    cli.add_argument("scenario", type=Path, help="scenario file (config/scenarios/*.yaml)")
    cli.add_argument("--controller", choices=CONTROLLERS, default="vet")
    cli.add_argument("--out", type=Path, required=True, help="output directory")
    cli.add_argument("--camera-mode", choices=("geometric", "render"), default="",
                     help="override the scenario's camera mode")
    cli.add_argument("--water", default="", metavar="PRESET",
                     help="a water preset of config/sim.yaml (tank, clear_pond, murky_pond, "
                          "very_murky) instead of the scenario's")
    cli.add_argument("--real-time", action="store_true", help="keep pace with the wall clock")
    cli.add_argument("--fcu", choices=("ros", "mavlink"), default="ros",
                     help="mavlink: through each robot's bridge and a fake autopilot (real time)")
    for robot, choices in (("auv", ("px4_velocity", "px4_uuv", "ardusub")),
                           ("asv", ("px4_velocity", "ardurover"))):
        cli.add_argument("--%s-autopilot" % robot, choices=choices, default="px4_velocity",
                         help="with --fcu mavlink: the %s's autopilot profile" % robot)
    cli.add_argument("--config", type=Path, default=config_file("vet.yaml"),
                     help="the VET configuration (e.g. with recovery.enabled: false)")
    return cli


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        with terminating_signals():
            m = run(args.scenario, args.controller, args.out, args.camera_mode, args.real_time,
                    fcu=args.fcu, vet_config=args.config, water=args.water,
                    autopilots={"auv": args.auv_autopilot, "asv": args.asv_autopilot})
    except (BagError, ConfigError, RunError, ValueError) as error:
        partial = args.out / "run.partial.bag"
        print("caves run: %s%s" % (error, " (the bag is kept as %s)" % partial
                                   if partial.exists() else ""), file=sys.stderr)
        return 1
    except KeyboardInterrupt as stop:
        signum = stopped_by(stop)
        partial = args.out / "run.partial.bag"
        print("caves run: stopped by %s; every process it started was stopped, no metrics "
              "written%s" % (signal.Signals(signum).name, ", the bag so far is %s" % partial
                             if partial.exists() else ""), file=sys.stderr)
        return 128 + signum
    recovery = "-" if m["recovery_time_s"] is None else "%.1f s" % m["recovery_time_s"]
    print("%s %s: max distance %.3f m, formation %s, recovery %s, %.1f s simulated at %.1fx "
          "real time -> %s" % (m["scenario"], m["controller"], m["max_projected_distance_m"],
                               "BROKEN" if m["formation_broken"] else "kept", recovery,
                               m["sim_time_s"], m["real_time_factor"], args.out / "metrics.json"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
