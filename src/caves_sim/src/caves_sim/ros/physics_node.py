"""physics: the simulated world as one node. Owns /clock and runs in lockstep with both robots'
controllers: each camera frame is answered by both (their tether_state for that image stamp and a
cmd_vel) before the world moves on, so runs are as fast as the loop allows and deterministic for
a seed. With ~real_time:=true it also keeps pace with the wall clock (for rviz).
With ~fcu:=mavlink the robots are flown through MAVLink instead (caves_sim.fcu): each robot's
bridge talks to a fake PX4 here, the run is in real time and starts once both are armed in
OFFBOARD, and U's depth and IMU come from its bridge.

Publishes  /clock; /sim/markers for rviz (only while subscribed); S: /mallard/pose; U (~fcu:=ros):
           /bluerov/depth, /bluerov/imu/data; per camera either
           <ns>/tag_detections (geometric) or <ns>/camera/image_raw + camera_info (render);
           ground truth for analysis only: /sim/<robot>/ground_truth (nav_msgs/Odometry),
           /sim/<robot>/disturbance (geometry_msgs/WrenchStamped, world frame).
Subscribes <ns>/cmd_vel (~fcu:=ros) and <ns>/tether_state of both robots, S's path.
Records   with ~bag: the run's bag, written here (caves_sim.ros.recorder): every frame of what
           it publishes (not the images) and what the robots publish (RECORDED_FROM_ROBOTS).
Parameters ~scenario (file), ~sim_config (file), ~vet (config/vet.yaml via rosparam),
           ~camera_mode (override), ~water (a preset of sim.yaml; '' = the scenario's),
           ~real_time (false), ~answer_timeout_s (10, wall),
           ~fcu (ros | mavlink), ~fcu_urls ({auv: udpout:HOST:PORT, asv: ...}, mavlink only),
           ~bag ('' = none).
"""
import gc
import math
import sys
import threading
import time
from typing import Dict, Optional

import rospy
from geometry_msgs.msg import PoseStamped as PoseStampedType
from geometry_msgs.msg import Twist, WrenchStamped
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, Imu
from visualization_msgs.msg import MarkerArray

from caves_bridge.fakes import FAKES
from caves_common.config import (
    MAP_FRAME,
    ROBOTS,
    SIM_DISTURBANCE_TOPIC,
    SIM_TRUTH_TOPIC,
    ConfigError,
    parse_config,
)
from caves_common.frames import quaternion_from_rotation, rotation_from_rpy
from caves_control.ros.startup import release_clock
from caves_msgs.msg import Depth, ImagePoint, TagDetection, TagDetectionArray, TetherState
from caves_sim.cameras import Camera
from caves_sim.fcu import SimulatedFcus
from caves_sim.frame import observe
from caves_sim.render import Renderer
from caves_sim.ros.markers import world_markers
from caves_sim.ros.recorder import RunRecorder
from caves_sim.scenario import load_scenario
from caves_sim.sim_config import load_sim_config
from caves_sim.world import Sensors, World


def _quaternion(roll: float, pitch: float, yaw: float):
    return quaternion_from_rotation(rotation_from_rpy(roll, pitch, yaw))


class PhysicsNode:
    def __init__(self) -> None:
        try:
            self.vet = parse_config(rospy.get_param("~vet"))
            self.sim = load_sim_config(rospy.get_param("~sim_config"))
            self.scenario = load_scenario(rospy.get_param("~scenario"))
            self.world = World(self.sim, self.scenario)
            self.water = self.sim.water(rospy.get_param("~water", "") or self.scenario.water)
        except (ConfigError, KeyError, OSError) as error:
            rospy.logfatal("physics: configuration refused: %s", error)
            sys.exit(1)
        self.mode = rospy.get_param("~camera_mode", "") or self.scenario.camera_mode
        if self.mode not in ("geometric", "render"):
            rospy.logfatal("physics: ~camera_mode must be geometric or render, got %r", self.mode)
            sys.exit(1)
        self.fcus: Optional[SimulatedFcus] = None
        fcu = rospy.get_param("~fcu", "ros")
        if fcu not in ("ros", "mavlink"):
            rospy.logfatal("physics: ~fcu must be ros or mavlink, got %r", fcu)
            sys.exit(1)
        if fcu == "mavlink":
            urls = rospy.get_param("~fcu_urls", {})
            if not isinstance(urls, dict) or set(urls) != set(ROBOTS):
                rospy.logfatal("physics: ~fcu_urls must map auv and asv to MAVLink URLs, got %r",
                               urls)
                sys.exit(1)
            autopilots = rospy.get_param("~autopilots", {})
            if not isinstance(autopilots, dict) or set(autopilots) != set(ROBOTS) \
                    or not set(autopilots.values()) <= set(FAKES):
                rospy.logfatal("physics: ~autopilots must map auv and asv to one of %s, got %r",
                               ", ".join(sorted(FAKES)), autopilots)
                sys.exit(1)
            self.fcus = SimulatedFcus(urls, autopilots)
        self.real_time = rospy.get_param("~real_time", False) or self.fcus is not None
        self.timeout = rospy.get_param("~answer_timeout_s", 10.0)
        self.cameras = {r: Camera(self.vet, self.sim.cameras, r, self.scenario.dropouts,
                                  self.water) for r in ROBOTS}
        seed = self.scenario.seed
        self.renderers = ({r: Renderer(self.cameras[r], self.sim, self.water, seed + i)
                           for i, r in enumerate(ROBOTS)} if self.mode == "render" else {})
        ns = {r: "/" + self.vet.robot(r).namespace for r in ROBOTS}
        self.ns = ns
        # Synchronous publishers (queue_size=None): no hand-over to a sender thread per frame and
        # connection, which halves the cost of a frame; the lockstep waits for answers anyway.
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=None)
        release_clock()
        if self.fcus is None:   # otherwise U's bridge publishes them from MAVLink
            self.depth_pub = rospy.Publisher(ns["auv"] + "/depth", Depth, queue_size=None)
            self.imu_pub = rospy.Publisher(ns["auv"] + "/imu/data", Imu, queue_size=None)
        self.pose_pub = rospy.Publisher(ns["asv"] + "/pose", PoseStampedType, queue_size=None)
        self.truth_pub = {r: rospy.Publisher(SIM_TRUTH_TOPIC % r, Odometry, queue_size=None)
                          for r in ROBOTS}
        self.force_pub = {r: rospy.Publisher(SIM_DISTURBANCE_TOPIC % r, WrenchStamped,
                                             queue_size=None)
                          for r in ROBOTS}
        if self.mode == "geometric":
            self.camera_pub = {r: rospy.Publisher(ns[r] + "/tag_detections", TagDetectionArray,
                                                  queue_size=None) for r in ROBOTS}
        else:
            self.camera_pub = {r: rospy.Publisher(ns[r] + "/camera/image_raw", Image,
                                                  queue_size=None)
                               for r in ROBOTS}
            self.info_pub = {r: rospy.Publisher(ns[r] + "/camera/camera_info", CameraInfo,
                                                queue_size=None) for r in ROBOTS}
        self.marker_pub = rospy.Publisher("/sim/markers", MarkerArray, queue_size=1)
        self.frame_stamp = rospy.Time(0)
        bag = rospy.get_param("~bag", "")
        self.recorder: Optional[RunRecorder] = RunRecorder(bag, lambda: self.frame_stamp) \
            if bag else None
        if self.recorder is not None:
            for r in ROBOTS:   # what the robots publish that the physics does not subscribe
                if self.mode == "render":
                    self.recorder.subscribe(ns[r] + "/tag_detections", TagDetectionArray)
                if self.fcus is not None:
                    self.recorder.subscribe(ns[r] + "/cmd_vel", Twist)
            if self.fcus is not None:
                self.recorder.subscribe(ns["auv"] + "/depth", Depth)
                self.recorder.subscribe(ns["auv"] + "/imu/data", Imu)
        self.states: Dict[str, TetherState] = {}
        self.first_sensors: Optional[Sensors] = None
        self.cond = threading.Condition()
        self.commands: Dict[str, tuple] = {r: (0.0,) * 6 for r in ROBOTS}
        self.cmd_count = {r: 0 for r in ROBOTS}
        self.answered = {r: -1.0 for r in ROBOTS}
        self.subs = []
        for r in ROBOTS:
            if self.fcus is None:
                self.subs.append(rospy.Subscriber(ns[r] + "/cmd_vel", Twist, self.on_cmd, r,
                                                  queue_size=None, tcp_nodelay=True))
            self.subs.append(rospy.Subscriber(ns[r] + "/tether_state", TetherState, self.on_state,
                                              r, queue_size=None, tcp_nodelay=True))

    def publish_clock(self, stamp: rospy.Time) -> None:
        """/clock, and this node's own time (it does not listen to its own /clock)."""
        self.clock_pub.publish(Clock(clock=stamp))
        rospy.rostime._set_rostime(stamp)

    def record(self, topic: str, msg, stamp: Optional[rospy.Time] = None) -> None:
        if self.recorder is not None:
            self.recorder.write(topic, msg, stamp)

    def emit(self, pub: rospy.Publisher, msg, stamp: rospy.Time) -> None:
        """Publish one of the frame's messages and record it."""
        pub.publish(msg)
        self.record(pub.name, msg, stamp)

    def on_cmd(self, msg: Twist, robot: str) -> None:
        self.record(self.ns[robot] + "/cmd_vel", msg)
        u = (msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.x, msg.angular.y, msg.angular.z)
        with self.cond:
            self.commands[robot] = tuple(v if math.isfinite(v) else 0.0 for v in u)
            self.cmd_count[robot] += 1
            self.cond.notify_all()

    def on_state(self, msg: TetherState, robot: str) -> None:
        self.record(self.ns[robot] + "/tether_state", msg)
        with self.cond:
            self.states[robot] = msg
            # a watchdog's STALE state is not an answer to a frame: counting it once let the
            # world move on without a controller, which then fell further behind
            if msg.mode != TetherState.STALE:
                self.answered[robot] = max(self.answered[robot], msg.header.stamp.to_sec())
            self.cond.notify_all()

    def wait_for_stacks(self) -> None:
        """Until both controllers (and, in render mode, detectors) are connected, the recorder's
        own subscriptions too, so that the bag holds the run from its first frame, and with
        ~fcu:=mavlink both fake PX4s armed in OFFBOARD."""
        deadline = time.monotonic() + 60.0
        while not rospy.is_shutdown():
            if self.fcus is not None:
                self.fcus.poll(self.world)
            sensors = self.fcus.engaged() if self.fcus else self.depth_pub.get_num_connections() > 0
            ready = all(self.camera_pub[r].get_num_connections() > 0 for r in ROBOTS) and \
                all(s.get_num_connections() > 0 for s in self.subs) and sensors and \
                self.pose_pub.get_num_connections() > 0 and \
                (self.recorder is None or self.recorder.connected())
            if ready:
                return
            if time.monotonic() > deadline:
                rospy.logfatal("physics: the robot stacks did not connect within 60 s")
                sys.exit(1)
            time.sleep(0.02)

    def publish_sensors(self, stamp: rospy.Time, s: Sensors, record: bool = True) -> None:
        """S's SLAM pose, and U's depth and IMU unless its bridge gives them; recorded unless
        ``record`` is false (before the run)."""
        send = self.emit if record else (lambda pub, msg, _stamp: pub.publish(msg))
        pose = PoseStampedType()
        pose.header.stamp, pose.header.frame_id = stamp, MAP_FRAME
        pose.pose.position.x, pose.pose.position.y = s.asv_pose[0], s.asv_pose[1]
        q = pose.pose.orientation
        q.x, q.y, q.z, q.w = _quaternion(0.0, 0.0, s.asv_pose[2])
        send(self.pose_pub, pose, stamp)
        if self.fcus is not None:
            return
        depth = Depth()
        depth.header.stamp, depth.z = stamp, s.auv_depth
        depth.header.frame_id = self.ns["auv"][1:] + "/base_link"
        imu = Imu()
        imu.header.stamp, imu.header.frame_id = stamp, self.ns["auv"][1:] + "/base_link"
        q = imu.orientation
        q.x, q.y, q.z, q.w = _quaternion(*s.auv_attitude)
        send(self.depth_pub, depth, stamp)
        send(self.imu_pub, imu, stamp)

    def publish_frame(self, stamp: rospy.Time) -> None:
        w = self.world
        self.publish_clock(stamp)
        frame = observe(w, self.cameras, self.mode == "geometric", self.first_sensors)
        self.first_sensors = None
        self.publish_sensors(stamp, frame.sensors)
        for r in ROBOTS:
            v = w.vehicle(r)
            odom = Odometry()
            odom.header.stamp, odom.header.frame_id = stamp, MAP_FRAME
            odom.child_frame_id = self.ns[r][1:] + "/base_link"
            p = odom.pose.pose.position
            p.x, p.y, p.z = v.eta[:3]
            q = odom.pose.pose.orientation
            q.x, q.y, q.z, q.w = _quaternion(*v.eta[3:])
            t = odom.twist.twist
            t.linear.x, t.linear.y, t.linear.z = v.nu[:3]
            t.angular.x, t.angular.y, t.angular.z = v.nu[3:]
            self.emit(self.truth_pub[r], odom, stamp)
            f = WrenchStamped()
            f.header.stamp, f.header.frame_id = stamp, MAP_FRAME
            f.wrench.force.x, f.wrench.force.y, f.wrench.force.z = w.external_force(r)
            self.emit(self.force_pub[r], f, stamp)
        if self.marker_pub.get_num_connections() > 0:   # rviz is watching
            with self.cond:
                states = dict(self.states)
            self.marker_pub.publish(world_markers(
                stamp, self.sim.tank, {r: w.vehicle(r).eta for r in ROBOTS},
                {r: self.vet.robot(r).tag_mount for r in ROBOTS}, self.vet.tag_size_m, states))
        for r in ROBOTS:
            seen = frame.cameras[r]
            frame_id = self.ns[r][1:] + "/camera_optical_frame"
            if self.mode == "geometric":
                msg = TagDetectionArray()
                msg.header.stamp, msg.header.frame_id = stamp, frame_id
                msg.image_width, msg.image_height = self.vet.camera.width, self.vet.camera.height
                for tag_id, corners in seen.detections:
                    d = TagDetection()
                    d.id = tag_id
                    d.corners = [ImagePoint(x, y) for x, y in corners]
                    msg.detections.append(d)
                self.emit(self.camera_pub[r], msg, stamp)
            else:
                pixels = self.renderers[r].render(seen.view, seen.dropped)
                img = Image()
                img.header.stamp, img.header.frame_id = stamp, frame_id
                img.height, img.width = pixels.shape
                img.encoding, img.step = "mono8", pixels.shape[1]
                img.data = pixels.tobytes()
                self.info_pub[r].publish(self.camera_info(stamp, frame_id))
                self.camera_pub[r].publish(img)

    def camera_info(self, stamp: rospy.Time, frame_id: str) -> CameraInfo:
        c = self.vet.camera
        info = CameraInfo()
        info.header.stamp, info.header.frame_id = stamp, frame_id
        info.width, info.height, info.distortion_model = c.width, c.height, "plumb_bob"
        info.D = [0.0] * 5
        info.K = [c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0]
        info.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        info.P = [c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
        return info

    def wait_for_mission(self) -> None:
        """S's planner publishes its path once it has S's first pose: the world publishes its
        first instant's sensors until the path exists, so that S starts on the same frame every
        run. They are the very samples the first frame publishes again (drawn once), so a
        controller answers the first frame alike whichever copy it holds."""
        got = threading.Event()
        topic = self.ns["asv"] + "/path"

        def on_path(msg: Path) -> None:
            if not got.is_set():
                self.record(topic, msg)
                got.set()

        sub = rospy.Subscriber(topic, Path, on_path, queue_size=1)
        deadline = time.monotonic() + 30.0
        self.first_sensors = self.world.sensors()
        while not got.is_set() and not rospy.is_shutdown():
            if time.monotonic() > deadline:
                rospy.logfatal("physics: S's mission planner published no path within 30 s")
                sys.exit(1)
            self.publish_sensors(rospy.Time.from_sec(self.world.time), self.first_sensors,
                                 record=False)
            if self.fcus is not None:
                self.fcus.poll(self.world)
            got.wait(0.1)
        sub.unregister()

    def lockstep_frame(self, stamp: rospy.Time):
        """Publish the frame and wait until both controllers answered it: (commands, answered)."""
        with self.cond:
            counts = dict(self.cmd_count)
        self.publish_frame(stamp)
        t = stamp.to_sec()
        deadline = time.monotonic() + self.timeout
        with self.cond:
            # in slices, so that a shutdown (Ctrl-C, SIGTERM) is seen within 0.1 s, not after
            # the whole timeout (12.6 s to stop, before)
            while not (ok := all(self.answered[r] >= t - 1e-9 and self.cmd_count[r] > counts[r]
                                 for r in ROBOTS)):
                left = deadline - time.monotonic()
                if left <= 0.0 or rospy.is_shutdown():
                    break
                self.cond.wait(min(left, 0.1))
            commands = dict(self.commands)
        if not ok:
            rospy.logwarn_throttle(5.0, "physics: frame at %.3f s not answered by both "
                                   "controllers within %.1f s" % (t, self.timeout))
        return commands, ok

    def close_bag(self) -> None:
        """Once the last frame's messages from the robots are in (bounded wait: what is still
        missing then is found by ./caves run's check), close the bag."""
        if self.recorder is None:
            return
        last = self.frame_stamp.to_sec()
        topics = [self.ns[r] + "/tether_state" for r in ROBOTS]
        if self.mode == "render":
            topics += [self.ns[r] + "/tag_detections" for r in ROBOTS]
        if not self.recorder.await_stamp(topics, last, self.timeout):
            rospy.logwarn("physics: the robots' messages of the last frame did not all arrive "
                          "within %.1f s" % self.timeout)
        self.recorder.close()

    def run(self) -> None:
        """The run; the bag is closed on every way out (a shutdown mid-run included), so it is
        always indexed and readable."""
        try:
            self._run()
        finally:
            if self.recorder is not None:
                self.recorder.close()

    def _run(self) -> None:
        self.wait_for_stacks()
        self.wait_for_mission()
        # Everything made so far (modules, message classes, the world) lives for the run: frozen,
        # the collector no longer walks it on each full collection (~10 % of a frame's CPU).
        gc.freeze()
        frames = int(round(self.scenario.duration * self.sim.camera_rate_hz))
        rospy.loginfo("physics: %s, %s cameras, %d frames", self.scenario.name, self.mode, frames)
        start = time.monotonic()
        late = 0
        for k in range(frames):
            if rospy.is_shutdown():
                return
            stamp = rospy.Time.from_sec(self.world.time)
            self.frame_stamp = stamp
            if self.fcus is not None:   # real time: the latest setpoints, no lockstep
                self.fcus.poll(self.world)
                self.publish_frame(stamp)
                commands = self.fcus.commands()
            else:
                commands, answered = self.lockstep_frame(stamp)
                late += not answered
            self.world.step_frame(commands)
            if self.real_time:
                ahead = self.world.time - (time.monotonic() - start)
                if ahead > 0:
                    time.sleep(ahead)
        self.publish_clock(rospy.Time.from_sec(self.world.time))
        wall = time.monotonic() - start
        self.close_bag()
        result: Dict[str, object] = {"sim_time_s": self.world.time, "wall_time_s": wall,
                                     "unanswered_frames": late, "frames": frames,
                                     "camera_rate_hz": self.sim.camera_rate_hz}
        if self.fcus is not None:
            result["fcu_inactive_frames"] = dict(self.fcus.inactive_frames)
            result["fcu_ignored_setpoints"] = {r: f.ignored for r, f in self.fcus.fakes.items()}
            result["autopilots"] = dict(self.fcus.autopilots)
            self.fcus.close()
        rospy.set_param("/sim/result", result)
        rospy.loginfo("physics: done, %.1f s simulated in %.1f s (%.1fx), %d frames unanswered",
                      self.world.time, wall, self.world.time / max(wall, 1e-9), late)


def main() -> None:
    rospy.init_node("physics")
    node = PhysicsNode()
    node.run()
