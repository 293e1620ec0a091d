"""./caves run: one scenario on its own ROS master, headless, recorded and measured.

Starts roscore on a free port, roslaunches launch/sim.launch on it (the physics node and both
robots' stacks), records DIR/run.bag, checks that the bag holds every frame of every analysed
topic (and otherwise exits non-zero naming the topic, the missing frames and the first gap, with
no metrics.json), writes DIR/metrics.json from the bag (caves_analysis) and stops every process it
started, also on failure or Ctrl-C. Logs go to DIR/logs/.
"""
import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Dict, Iterator, Optional, Sequence, Tuple

import numpy as np
import rosgraph

from caves_analysis.analysis import analysis_of
from caves_analysis.metrics import MetricParams, metrics_of
from caves_analysis.pairing import check_frames
from caves_analysis.run_data import RunData, Topics
from caves_common.config import ROBOTS, load_config
from caves_common.validation import ConfigError
from caves_control.controller import CONTROLLERS
from caves_sim.scenario import load_scenario
from caves_sim.sim_config import load_sim_config
from caves_sim.world import check_in_tank

ROOT = Path(__file__).resolve().parents[4]


class RunError(RuntimeError):
    pass


def free_port(kind: int = socket.SOCK_STREAM) -> int:
    """A free loopback port, TCP (the master) or UDP (socket.SOCK_DGRAM: MAVLink)."""
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(process: Optional[subprocess.Popen], grace_s: float = 10.0) -> None:
    """SIGINT to the process group (roslaunch and rosbag close cleanly), then SIGTERM, SIGKILL."""
    if process is None or process.poll() is not None:
        return
    for sig, wait in ((signal.SIGINT, grace_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            return
        try:
            process.wait(wait)
            return
        except subprocess.TimeoutExpired:
            continue


@contextmanager
def ros_master(logs: Path, extra_env: Optional[Dict[str, str]] = None
               ) -> Iterator[Tuple[Dict[str, str], rosgraph.Master]]:
    """roscore on a free port, logging into logs/: yields the environment for processes that
    use it and a client of it; stops it on leaving, also on failure."""
    port = free_port()
    uri = "http://127.0.0.1:%d" % port
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_LOG_DIR=str(logs), ROS_HOME=str(logs),
               **(extra_env or {}))
    roscore = None
    try:
        with open(logs / "roscore.log", "w") as log:
            roscore = subprocess.Popen(["roscore", "-p", str(port)], stdout=log,
                                       stderr=subprocess.STDOUT, env=env, start_new_session=True)
        master = rosgraph.Master("/caves_run", master_uri=uri)
        deadline = time.monotonic() + 30.0
        while not master.is_online():
            if roscore.poll() is not None or time.monotonic() > deadline:
                raise RunError("roscore did not start on port %d (log: %s)"
                               % (port, logs / "roscore.log"))
            time.sleep(0.05)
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
            command = ["roslaunch", str(ROOT / "launch" / "sim.launch")] + list(args)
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
        vet_config: Path = ROOT / "config" / "vet.yaml") -> Dict:
    """One scenario run; metrics.json from its bag. With ``figures_title`` the bag's full analysis
    (figures and PnP reconstruction, caves_analysis.analysis) comes with it, from the same reading.
    With fcu="mavlink" the robots fly through their PX4 bridges and fake PX4s, in real time."""
    scenario = load_scenario(str(scenario_path))   # refuses a bad file before anything starts
    check_in_tank(scenario, load_sim_config(str(ROOT / "config" / "sim.yaml")))
    config = load_config(str(vet_config))
    out.mkdir(parents=True, exist_ok=True)
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    bag = out / "run.bag"
    if bag.exists():
        bag.unlink()
    mode = camera_mode or scenario.camera_mode
    started = time.monotonic()
    args = ["scenario:=%s" % scenario_path.resolve(), "controller:=%s" % controller,
            "camera_mode:=%s" % mode, "bag:=%s" % bag.resolve(),
            "real_time:=%s" % ("true" if real_time else "false"), "fcu:=%s" % fcu,
            "vet_config:=%s" % Path(vet_config).resolve()]
    args += ["%s_namespace:=%s" % (r, config.robot(r).namespace) for r in ROBOTS]
    if fcu == "mavlink":
        real_time = True
        args += ["auv_fcu_port:=%d" % free_port(socket.SOCK_DGRAM),
                 "asv_fcu_port:=%d" % free_port(socket.SOCK_DGRAM)]
    with ros_master(logs) as (env, master):
        result = simulate(env, master, logs, args,
                          scenario.duration * (1.5 if real_time else 1.0) + 300.0)
    if not bag.exists():
        raise RunError("no bag was recorded (log: %s)" % (logs / "launch.log"))
    topics = Topics.of(config)
    run_data = RunData.load(bag, topics)
    verify_frames(run_data, topics, bag, result["frames"], result["camera_rate_hz"])
    if figures_title is None:
        metrics = metrics_of(run_data, MetricParams.of(config, scenario.break_distance_m))
    else:
        metrics = analysis_of(run_data, out, config, scenario.break_distance_m, figures_title)
    metrics.update({
        "scenario": scenario.name, "controller": controller, "camera_mode": mode,
        "wall_time_s": result["wall_time_s"],
        "real_time_factor": metrics["sim_time_s"] / max(result["wall_time_s"], 1e-9),
        "run_wall_time_s": time.monotonic() - started,
        "unanswered_frames": result["unanswered_frames"], "fcu": fcu,
    })
    for key in ("fcu_inactive_frames", "fcu_ignored_setpoints"):
        if key in result:
            metrics[key] = result[key]
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    return metrics


def parser() -> argparse.ArgumentParser:
    cli = argparse.ArgumentParser(prog="caves run", description=__doc__.splitlines()[0])
    cli.add_argument("scenario", type=Path, help="scenario file (config/scenarios/*.yaml)")
    cli.add_argument("--controller", choices=CONTROLLERS, default="vet")
    cli.add_argument("--out", type=Path, required=True, help="output directory")
    cli.add_argument("--camera-mode", choices=("geometric", "render"), default="",
                     help="override the scenario's camera mode")
    cli.add_argument("--real-time", action="store_true", help="keep pace with the wall clock")
    cli.add_argument("--fcu", choices=("ros", "mavlink"), default="ros",
                     help="mavlink: through each robot's PX4 bridge and a fake PX4 (real time)")
    cli.add_argument("--config", type=Path, default=ROOT / "config" / "vet.yaml",
                     help="the VET configuration (e.g. with recovery.enabled: false)")
    return cli


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        m = run(args.scenario, args.controller, args.out, args.camera_mode, args.real_time,
                fcu=args.fcu, vet_config=args.config)
    except (ConfigError, RunError) as error:
        print("caves run: %s" % error, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("caves run: interrupted; every process it started was stopped", file=sys.stderr)
        return 130
    recovery = "-" if m["recovery_time_s"] is None else "%.1f s" % m["recovery_time_s"]
    print("%s %s: max distance %.3f m, formation %s, recovery %s, %.1f s simulated at %.1fx "
          "real time -> %s" % (m["scenario"], m["controller"], m["max_projected_distance_m"],
                               "BROKEN" if m["formation_broken"] else "kept", recovery,
                               m["sim_time_s"], m["real_time_factor"], args.out / "metrics.json"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
