"""Small bags written with rosbags, whose metrics are known by construction."""
from pathlib import Path
from typing import Dict, Optional, Sequence

import numpy as np
from rosbags.rosbag1 import Writer

from caves_analysis.bagio import typestore

STORE = typestore()
T = STORE.types


def _time(t: float):
    sec = int(np.floor(t))
    return T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((t - sec) * 1e9)))


def _header(t: float, frame: str = "map"):
    return T["std_msgs/msg/Header"](seq=0, stamp=_time(t), frame_id=frame)


def _vec(x=0.0, y=0.0, z=0.0):
    return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def _pose(x, y, z=0.0):
    return T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=x, y=y, z=z),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))


def odometry(t, x, y, z, vx=0.0):
    cov = np.zeros(36)
    return T["nav_msgs/msg/Odometry"](
        header=_header(t), child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(x, y, z), covariance=cov),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=_vec(vx), angular=_vec()), covariance=cov))


def tether_state(t, los: bool):
    twist = T["geometry_msgs/msg/Twist"](linear=_vec(), angular=_vec())
    return T["caves_msgs/msg/TetherState"](
        header=_header(t), zone_x=0 if los else 3, zone_y=0 if los else 3, zone=0 if los else 3,
        line_of_sight=los, time_since_seen_s=0.0, error_x=0.0, error_y=0.0, error_rate_x=0.0,
        error_rate_y=0.0, yaw_error=0.0, camera_command=_vec(), body_command=twist,
        mode=0 if los else 2, rejected_inputs=0, last_rejection="")


def wrench(t, fx):
    return T["geometry_msgs/msg/WrenchStamped"](
        header=_header(t), wrench=T["geometry_msgs/msg/Wrench"](force=_vec(fx), torque=_vec()))


def twist(vx):
    return T["geometry_msgs/msg/Twist"](linear=_vec(vx), angular=_vec())


def path(points):
    poses = [T["geometry_msgs/msg/PoseStamped"](header=_header(0.0), pose=_pose(x, y))
             for x, y in points]
    return T["nav_msgs/msg/Path"](header=_header(0.0), poses=poses)


def write_run(bag: Path, t: Sequence[float], auv_xy: np.ndarray, asv_xy: np.ndarray,
              los_auv: Sequence[bool], los_asv: Sequence[bool], force_auv: Sequence[float],
              speed_auv: Sequence[float], goal: Optional[Sequence[float]] = None,
              skip: Sequence[str] = (), holes: Optional[Dict[str, np.ndarray]] = None,
              restamp: Optional[Dict[str, np.ndarray]] = None,
              repeat: Optional[Dict[str, np.ndarray]] = None) -> Path:
    """holes: topic -> boolean mask over t of the samples that topic loses; restamp: topic ->
    the header stamps of its samples (instead of t); repeat: topic -> boolean mask of the samples
    written twice."""
    topics = {
        "/sim/auv/ground_truth": "nav_msgs/msg/Odometry",
        "/sim/asv/ground_truth": "nav_msgs/msg/Odometry",
        "/sim/auv/disturbance": "geometry_msgs/msg/WrenchStamped",
        "/bluerov/tether_state": "caves_msgs/msg/TetherState",
        "/mallard/tether_state": "caves_msgs/msg/TetherState",
        "/bluerov/cmd_vel": "geometry_msgs/msg/Twist",
        "/mallard/cmd_vel": "geometry_msgs/msg/Twist",
        "/mallard/path": "nav_msgs/msg/Path"}
    with Writer(bag) as writer:
        conns = {topic: writer.add_connection(topic, kind, typestore=STORE)
                 for topic, kind in topics.items() if topic not in skip}

        def put(topic, stamp, msg, i=None):
            if i is not None and holes and topic in holes and holes[topic][i]:
                return
            if topic in conns:
                raw = STORE.serialize_ros1(msg, topics[topic])
                for _ in range(2 if i is not None and repeat and topic in repeat
                               and repeat[topic][i] else 1):
                    writer.write(conns[topic], int(stamp * 1e9), raw)

        def at(topic, i):
            return float(restamp[topic][i]) if restamp and topic in restamp else t[i]

        if goal is not None:
            put("/mallard/path", 0.0, path([goal]))
        for i, ti in enumerate(t):
            put("/sim/auv/ground_truth", ti, odometry(ti, auv_xy[i, 0], auv_xy[i, 1], -1.0,
                                                      speed_auv[i]), i)
            put("/sim/asv/ground_truth", ti, odometry(ti, asv_xy[i, 0], asv_xy[i, 1], 0.0), i)
            put("/sim/auv/disturbance", ti, wrench(ti, force_auv[i]), i)
            put("/bluerov/tether_state", ti,
                tether_state(at("/bluerov/tether_state", i), bool(los_auv[i])), i)
            put("/mallard/tether_state", ti,
                tether_state(at("/mallard/tether_state", i), bool(los_asv[i])), i)
            put("/bluerov/cmd_vel", ti, twist(speed_auv[i]), i)
            put("/mallard/cmd_vel", ti, twist(0.0), i)
    return bag


def copy_with_hole(src: Path, dst: Path, topic: str, start_s: float, end_s: float) -> Path:
    """A copy of a bag without ``topic``'s messages recorded in [start_s, end_s): a recorder's
    drop, injected."""
    from rosbags.rosbag1 import Reader
    with Reader(src) as reader, Writer(dst) as writer:
        conns = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                             md5sum=c.digest) for c in reader.connections}
        for c, timestamp, raw in reader.messages():
            if c.topic == topic and start_s * 1e9 <= timestamp < end_s * 1e9:
                continue
            writer.write(conns[c.id], timestamp, raw)
    return dst
