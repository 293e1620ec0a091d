#!/usr/bin/env python3
"""make bench, the PX4 bridge: cmd_vel published here -> fcu_bridge -> UDP -> a fake PX4 in this
process, measured on one roscore of our own. Prints and saves (out/bench/bridge.json):
latency from publishing a cmd_vel to the first setpoint carrying it (it includes the wait for the
bridge's next setpoint tick, 0 to 50 ms at 20 Hz by design; commands published at 23 Hz, so some
are superseded before a tick and never sent, as on the robot), the setpoint rate and the jitter
of its intervals, and the bridge process's CPU share; then the same under a flood of FLOOD_HZ
datagrams a second claiming the FCU's ids from another address (docs/security.md): the bridge's
CPU share and the setpoints that still reached the FCU."""
import json
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from xmlrpc.client import ServerProxy

import numpy as np

from caves_bridge.fake_fcu import Telemetry
from caves_bridge.fake_px4 import FakePx4
from caves_experiments.runner import _stop, free_port, ros_master

ROOT = Path(__file__).resolve().parents[1]
COMMANDS, PERIOD_S, STEP = 400, 0.0437, 1e-4   # 23 Hz: publish phases sweep the 20 Hz tick
FLOOD_HZ, FLOOD_S = 20000, 3.0


class Arrivals:
    """The fake's record as (monotonic time, vx) of every setpoint."""

    def __init__(self) -> None:
        self.start = 0.0
        self.setpoints = []

    def write(self, line: str) -> None:
        event = json.loads(line)
        if event["event"] == "setpoint":
            self.setpoints.append((self.start + event["t"], event["v"][0]))

    def flush(self) -> None:
        pass


def cpu_seconds(pid: int) -> float:
    fields = Path("/proc/%d/stat" % pid).read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def flooded(port: int, pid: int, arrivals: Arrivals) -> dict:
    """FLOOD_S of FLOOD_HZ heartbeats with the FCU's ids (1/1) from another socket."""
    from pymavlink.dialects.v20 import common as mavlink
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    datagram = mavlink.MAVLink_heartbeat_message(12, 12, 0, 6 << 16, 4, 3).pack(
        mavlink.MAVLink(None, srcSystem=1, srcComponent=1))
    cpu0, wall0, first = cpu_seconds(pid), time.monotonic(), len(arrivals.setpoints)
    sent = 0
    while time.monotonic() - wall0 < FLOOD_S:
        for _ in range(100):
            sock.sendto(datagram, ("127.0.0.1", port))
        sent += 100
        time.sleep(max(0.0, wall0 + sent / FLOOD_HZ - time.monotonic()))
    cpu, wall = cpu_seconds(pid) - cpu0, time.monotonic() - wall0
    sock.close()
    return {"datagrams_per_s": sent / wall, "bridge_cpu_percent": 100.0 * cpu / wall,
            "setpoints_to_the_fcu_per_s": (len(arrivals.setpoints) - first) / wall}


def main(out: Path) -> int:
    out.parent.mkdir(parents=True, exist_ok=True)
    logs = out.parent / "bridge_logs"
    logs.mkdir(exist_ok=True)
    with ros_master(logs) as (env, master):
        os.environ.update({k: env[k] for k in ("ROS_MASTER_URI", "ROS_LOG_DIR", "ROS_HOME")})
        import rospy
        from geometry_msgs.msg import Twist
        port = free_port(socket.SOCK_DGRAM)
        arrivals = Arrivals()
        fake = FakePx4("udpout:127.0.0.1:%d" % port, "auv", record=arrivals)
        arrivals.start = fake.start
        stop = threading.Event()

        def serve() -> None:
            while not stop.is_set():
                fake.poll(Telemetry())
                time.sleep(0.0005)

        server = threading.Thread(target=serve, daemon=True)
        server.start()
        bridge = None
        try:
            with open(logs / "bridge.log", "w") as log:
                bridge = subprocess.Popen(
                    ["roslaunch", str(ROOT / "launch" / "bridge.launch"), "robot:=auv",
                     "namespace:=bluerov", "fcu_url:=udpin:127.0.0.1:%d" % port],
                    stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
            rospy.init_node("bench_bridge", disable_signals=True)
            pub = rospy.Publisher("/bluerov/cmd_vel", Twist, queue_size=10, tcp_nodelay=True)
            deadline = time.monotonic() + 30.0
            while not arrivals.setpoints or pub.get_num_connections() == 0:
                if time.monotonic() > deadline:
                    print("bench_bridge: the bridge did not come up (log: %s)"
                          % (logs / "bridge.log"))
                    return 1
                time.sleep(0.05)
            uri = rospy.get_master().lookupNode("/bluerov/fcu_bridge")[2]
            pid = ServerProxy(uri).getPid("/bench_bridge")[2]
            cpu0, wall0, first = cpu_seconds(pid), time.monotonic(), len(arrivals.setpoints)
            published = []
            for k in range(1, COMMANDS + 1):
                msg = Twist()
                msg.linear.x = k * STEP
                published.append((time.monotonic(), msg.linear.x))
                pub.publish(msg)
                time.sleep(PERIOD_S)
            time.sleep(0.2)
            cpu, wall = cpu_seconds(pid) - cpu0, time.monotonic() - wall0
            flood = flooded(port, pid, arrivals)
        finally:
            stop.set()
            server.join(2.0)
            fake.close()
            _stop(bridge)
        rospy.signal_shutdown("bench done")
    setpoints = arrivals.setpoints[first:]
    latency = []
    for t, value in published:
        seen = next((a for a, vx in setpoints if a >= t and abs(vx - value) < STEP / 10), None)
        if seen is not None:
            latency.append((seen - t) * 1e3)
    times = np.array([a for a, _ in setpoints])
    intervals = np.diff(times) * 1e3
    result = {
        "commands": COMMANDS, "sent_on": len(latency), "superseded": COMMANDS - len(latency),
        "latency_ms": {"median": float(np.median(latency)),
                       "p95": float(np.percentile(latency, 95)),
                       "max": float(np.max(latency))},
        "setpoint_rate_hz": float((len(times) - 1) / (times[-1] - times[0])),
        "setpoint_interval_ms": {"mean": float(np.mean(intervals)), "std": float(np.std(intervals)),
                                 "max": float(np.max(intervals))},
        "bridge_cpu_percent": 100.0 * cpu / wall,
        "flood": flood,
    }
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/bench/bridge.json")))
