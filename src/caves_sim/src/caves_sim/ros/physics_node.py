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
The lockstep's answers: caves_sim.ros.lockstep; the FCU modes: caves_sim.ros.fcu_mode; the
messages: caves_sim.ros.messages.
Parameters ~scenario (file), ~sim_config (file), ~vet (config/vet.yaml via rosparam),
           ~camera_mode (override), ~water (a preset of sim.yaml; '' = the scenario's),
           ~real_time (false), ~answer_timeout_s (10, wall),
           ~fcu (ros | mavlink), ~fcu_urls ({auv: udpout:HOST:PORT, asv: ...}, mavlink only),
           ~autopilots ({auv: PROFILE, asv: PROFILE}, mavlink only), ~bag ('' = none).
"""
import gc
import sys
import threading
import time
from typing import Dict, Iterable, Optional

import rosgraph
import rospy
from geometry_msgs.msg import PoseStamped, Twist, WrenchStamped
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import MarkerArray

from caves_common.config import (
    BASE_LINK,
    CAMERA_FRAME,
    ROBOTS,
    SIM_DISTURBANCE_TOPIC,
    SIM_TRUTH_TOPIC,
    ConfigError,
    parse_config,
)
from caves_control.ros.startup import release_clock
from caves_msgs.msg import TagDetectionArray, TetherState
from caves_sim.cameras import Camera, camera_seed
from caves_sim.frame import observe
from caves_sim.render import Renderer
from caves_sim.ros import messages
from caves_sim.ros.fcu_mode import fcu_mode
from caves_sim.ros.lockstep import Answers
from caves_sim.ros.markers import world_markers
from caves_sim.ros.recorder import RunRecorder
from caves_sim.scenario import load_scenario
from caves_sim.sim_config import load_sim_config
from caves_sim.world import Sensors, World


class PhysicsNode:
    def __init__(self) -> None:
        self.frame_stamp = rospy.Time(0)
        self.recorder: Optional[RunRecorder] = None
        try:
            self.vet = parse_config(rospy.get_param("~vet"))
            self.sim = load_sim_config(rospy.get_param("~sim_config"))
            self.scenario = load_scenario(rospy.get_param("~scenario"))
            self.world = World(self.sim, self.scenario)
            self.water = self.sim.water(rospy.get_param("~water", "") or self.scenario.water)
            self.mode = rospy.get_param("~camera_mode", "") or self.scenario.camera_mode
            if self.mode not in ("geometric", "render"):
                raise ConfigError("~camera_mode must be geometric or render, got %r" % self.mode)
            self.timeout = rospy.get_param("~answer_timeout_s", 10.0)
            robots = {r: self.vet.robot(r) for r in ROBOTS}
            self.answers = Answers(self.vet, self.record)
            self.fcu = fcu_mode(rospy.get_param("~fcu", "ros"), rospy.get_param("~fcu_urls", {}),
                                rospy.get_param("~autopilots", {}), self.vet, self.answers,
                                self.timeout)
            seeds = {r: camera_seed(self.scenario.seed, r) for r in ROBOTS}
            self.cameras = {r: Camera(self.vet, self.sim.cameras, r, self.scenario.dropouts,
                                      self.water, seeds[r]) for r in ROBOTS}
            self.renderers = ({r: Renderer(self.cameras[r], self.sim, self.water, seeds[r])
                               for r in ROBOTS} if self.mode == "render" else {})
        except (ConfigError, KeyError, OSError) as error:
            rospy.logfatal("physics: configuration refused: %s", error)
            sys.exit(1)
        self.real_time = rospy.get_param("~real_time", False) or self.fcu.real_time
        self.base_link = {r: robots[r].frame(BASE_LINK) for r in ROBOTS}
        self.camera_frame = {r: robots[r].frame(CAMERA_FRAME) for r in ROBOTS}
        # Synchronous publishers (queue_size=None): no hand-over to a sender thread per frame and
        # connection, which halves the cost of a frame; the lockstep waits for answers anyway.
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=None)
        release_clock()
        self.pose_pub = rospy.Publisher(robots["asv"].topic("pose"), PoseStamped, queue_size=None)
        self.truth_pub = {r: rospy.Publisher(SIM_TRUTH_TOPIC % r, Odometry, queue_size=None)
                          for r in ROBOTS}
        self.force_pub = {r: rospy.Publisher(SIM_DISTURBANCE_TOPIC % r, WrenchStamped,
                                             queue_size=None)
                          for r in ROBOTS}
        if self.mode == "geometric":
            self.camera_pub = {r: rospy.Publisher(robots[r].topic("tag_detections"),
                                                  TagDetectionArray, queue_size=None)
                               for r in ROBOTS}
        else:
            self.camera_pub = {r: rospy.Publisher(robots[r].topic("camera/image_raw"), Image,
                                                  queue_size=None)
                               for r in ROBOTS}
            self.info_pub = {r: rospy.Publisher(robots[r].topic("camera/camera_info"),
                                                CameraInfo, queue_size=None) for r in ROBOTS}
        self.marker_pub = rospy.Publisher("/sim/markers", MarkerArray, queue_size=1)
        bag = rospy.get_param("~bag", "")
        if bag:
            self.recorder = RunRecorder(bag, lambda: self.frame_stamp)
            # what the robots publish that the physics does not subscribe
            for r in ROBOTS if self.mode == "render" else ():
                self.recorder.subscribe(robots[r].topic("tag_detections"), TagDetectionArray)
            for topic, kind in self.fcu.recorded(self.vet):
                self.recorder.subscribe(topic, kind)
        self.first_sensors: Optional[Sensors] = None
        self.subs = []
        for r in ROBOTS:
            if self.fcu.takes_cmd_vel:
                self.subs.append(rospy.Subscriber(robots[r].topic("cmd_vel"), Twist,
                                                  self.answers.on_cmd, r, queue_size=None,
                                                  tcp_nodelay=True))
            self.subs.append(rospy.Subscriber(robots[r].topic("tether_state"), TetherState,
                                              self.answers.on_state, r, queue_size=None,
                                              tcp_nodelay=True))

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

    def wait_for_stacks(self) -> None:
        """Until both controllers (and, in render mode, detectors) are connected, the recorder's
        own subscriptions too, so that the bag holds the run from its first frame, and the FCU
        mode's sensors (~fcu:=mavlink: both fake autopilots armed in external control)."""
        deadline = time.monotonic() + 60.0
        master = rosgraph.Master(rospy.get_name())
        while not rospy.is_shutdown():
            ready = self.fcu.connected(self.world) and \
                all(self.camera_pub[r].get_num_connections() > 0 for r in ROBOTS) and \
                all(s.get_num_connections() > 0 for s in self.subs) and \
                self.pose_pub.get_num_connections() > 0 and \
                (self.recorder is None or self.recorder.connected()) and \
                self.subscribers_connected(master, [self.pose_pub, *self.camera_pub.values(),
                                                    *self.fcu.sensor_publishers])
            if ready:
                return
            if time.monotonic() > deadline:
                rospy.logfatal("physics: the robot stacks did not connect within 60 s")
                sys.exit(1)
            time.sleep(0.02)

    def subscribers_connected(self, master: rosgraph.Master,
                              pubs: Iterable[rospy.Publisher]) -> bool:
        """Every node of the robots' stacks (their namespaces: not a viewer such as rviz) that
        the master lists as subscribed to these topics holds its connection. A subscription
        registers at once and connects later (rospy, in a thread): a count met by S's planner let
        the first frame go while S's controller still missed the first pose, and it answered that
        frame without it (once, on a fully loaded machine). rospy keeps each connection's
        subscriber in its transport's endpoint_id; ROS 1 is frozen, so is this."""
        stacks = tuple("/%s/" % self.vet.robot(r).namespace.strip("/") for r in ROBOTS)
        _, subscribed, _ = master.getSystemState()
        listed = {topic: {n for n in nodes if n.startswith(stacks)} for topic, nodes in subscribed}
        return all(listed.get(p.resolved_name, set()) <=
                   {c.endpoint_id for c in p.impl.connections} for p in pubs)

    def publish_sensors(self, stamp: rospy.Time, s: Sensors, record: bool = True) -> None:
        """S's SLAM pose, and the FCU mode's (U's depth and IMU unless its bridge gives them);
        recorded unless ``record`` is false (before the run)."""
        send = self.emit if record else (lambda pub, msg, _stamp: pub.publish(msg))
        send(self.pose_pub, messages.planar_pose(stamp, *s.asv_pose), stamp)
        self.fcu.publish_sensors(send, stamp, s)

    def publish_frame(self, stamp: rospy.Time) -> None:
        w = self.world
        self.publish_clock(stamp)
        frame = observe(w, self.cameras, self.mode == "geometric", self.first_sensors)
        self.first_sensors = None
        self.publish_sensors(stamp, frame.sensors)
        for r in ROBOTS:
            v = w.vehicle(r)
            self.emit(self.truth_pub[r], messages.odometry(stamp, self.base_link[r], v.eta, v.nu),
                      stamp)
            self.emit(self.force_pub[r], messages.force(stamp, w.external_force(r)), stamp)
        if self.marker_pub.get_num_connections() > 0:   # rviz is watching
            self.marker_pub.publish(world_markers(
                stamp, self.sim.tank, {r: w.vehicle(r).eta for r in ROBOTS},
                {r: self.vet.robot(r).tag_mount for r in ROBOTS}, self.vet.tag_size_m,
                self.answers.states()))
        for r in ROBOTS:
            seen, frame_id = frame.cameras[r], self.camera_frame[r]
            if self.mode == "geometric":
                camera = self.vet.camera
                self.emit(self.camera_pub[r], messages.detections(
                    stamp, frame_id, camera.width, camera.height, seen.detections), stamp)
            else:
                pixels = self.renderers[r].render(seen.view, seen.dropped)
                self.info_pub[r].publish(messages.camera_info(stamp, frame_id, self.vet.camera))
                self.camera_pub[r].publish(messages.image(stamp, frame_id, pixels))

    def wait_for_mission(self) -> None:
        """S's planner publishes its path once it has S's first pose: the world publishes its
        first instant's sensors until the path exists, so that S starts on the same frame every
        run. They are the very samples the first frame publishes again (drawn once), so a
        controller answers the first frame alike whichever copy it holds."""
        got = threading.Event()
        topic = self.vet.robot("asv").topic("path")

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
            self.fcu.poll(self.world)
            got.wait(0.1)
        sub.unregister()

    def close_bag(self) -> None:
        """Once the last frame's messages from the robots are in (bounded wait: what is still
        missing then is found by ./caves run's check), close the bag."""
        if self.recorder is None:
            return
        last = self.frame_stamp.to_sec()
        topics = [self.vet.robot(r).topic("tether_state") for r in ROBOTS]
        if self.mode == "render":
            topics += [self.vet.robot(r).topic("tag_detections") for r in ROBOTS]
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
            commands, answered = self.fcu.step(self.world, stamp, self.publish_frame)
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
        result.update(self.fcu.result())
        self.fcu.close()
        rospy.set_param("/sim/result", result)
        rospy.loginfo("physics: done, %.1f s simulated in %.1f s (%.1fx), %d frames unanswered",
                      self.world.time, wall, self.world.time / max(wall, 1e-9), late)


def main() -> None:
    rospy.init_node("physics")
    node = PhysicsNode()
    node.run()
