"""vet_controller: one robot's controller F (eq:F_design) as a node, in the robot's namespace.

Subscribes  tag_detections (caves_msgs/TagDetectionArray) and the robot's self-state:
            U: depth (caves_msgs/Depth), imu/data (sensor_msgs/Imu);
            S: pose (geometry_msgs/PoseStamped, SLAM), goal (geometry_msgs/PoseStamped) or
               path (nav_msgs/Path).
Publishes   cmd_vel (geometry_msgs/Twist, body frame) and tether_state (caves_msgs/TetherState)
            for every detection array, and the safe command from a watchdog (a wall-clock
            thread: it survives ROS time jumping either way) while detections are stale.
Parameters  ~robot (auv | asv), ~parameter_set (sim | tank), ~vet (config/vet.yaml),
            ~controller (vet | baseline), ~watchdog_rate_hz (10), ~tf_timeout_s (10),
            S: ~area ([x0, x1, y0, y1] or its YAML text: the planner's area, which the
            recovery's search keeps to; none: unbounded),
            ~await_self_state_s (0: off; > 0: the lockstep simulation's waits, at most this long
            each, caves_control.ros.lockstep; and no watchdog, see __init__).
"""
import gc
import sys
import threading
import time
from typing import Optional, cast

import numpy as np
import rospy
import tf2_ros
import yaml
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Path
from sensor_msgs.msg import Imu

from caves_common.config import BASE_LINK, CAMERA_FRAME, RobotConfig
from caves_common.frames import rotation_from_quaternion, rpy_from_rotation
from caves_control.controller import (
    CONTROLLERS,
    AsvController,
    AuvController,
    ControlOutput,
    make_controller,
)
from caves_control.ros.lockstep import Lockstep
from caves_control.ros.startup import load_validated_config
from caves_control.tether import Detection, Mode, zone_of
from caves_msgs.msg import Depth, TagDetectionArray, TetherState

ROTATION_TOLERANCE = 1e-3


def _yaw(q) -> float:
    return rpy_from_rotation(rotation_from_quaternion(q.x, q.y, q.z, q.w))[2]


def _pose2d(msg: PoseStamped):
    p = msg.pose.position
    return (p.x, p.y, _yaw(msg.pose.orientation))


def _twist(u) -> Twist:
    msg = Twist()
    msg.linear.x, msg.linear.y, msg.linear.z = u[0], u[1], u[2]
    msg.angular.x, msg.angular.y, msg.angular.z = u[3], u[4], u[5]
    return msg


def _camera_rotation(robot: RobotConfig, timeout_s: float) -> np.ndarray:
    """T_CB from tf2: base_link <- camera optical frame, checked against the validated config.
    With mounting_tf the two agree by construction; the check is for a robot whose tf comes from
    elsewhere (a URDF through robot_state_publisher), which the connectivity check never saw."""
    buffer = tf2_ros.Buffer()
    tf2_ros.TransformListener(buffer)
    base, camera = robot.frame(BASE_LINK), robot.frame(CAMERA_FRAME)
    expected = robot.camera_mount.rotation
    # Polled on the wall clock: under simulated time the clock only starts once the controllers
    # are up, and tf2's own timeout would wait for it forever.
    deadline = time.monotonic() + timeout_s
    while not buffer.can_transform(base, camera, rospy.Time(0)):
        if time.monotonic() > deadline or rospy.is_shutdown():
            rospy.logfatal("no transform %s <- %s within %.1f s (is mounting_tf running?)",
                           base, camera, timeout_s)
            sys.exit(1)
        time.sleep(0.02)
    t = buffer.lookup_transform(base, camera, rospy.Time(0))
    q = t.transform.rotation
    rotation = rotation_from_quaternion(q.x, q.y, q.z, q.w)
    if np.max(np.abs(rotation - expected)) > ROTATION_TOLERANCE:
        rospy.logfatal("tf gives a camera mounting %s <- %s that differs from the configuration "
                       "the connectivity check approved; publish the mountings with mounting_tf",
                       base, camera)
        sys.exit(1)
    return rotation


class ControllerNode:
    def __init__(self) -> None:
        config = load_validated_config()
        robot_name = rospy.get_param("~robot")
        parameter_set = rospy.get_param("~parameter_set", "sim")
        mode = rospy.get_param("~controller", "vet")
        if mode not in CONTROLLERS:
            rospy.logfatal("configuration refused: ~controller: expected vet or baseline, got %r",
                           mode)
            sys.exit(1)
        robot = config.robot(robot_name)
        rotation = _camera_rotation(robot, rospy.get_param("~tf_timeout_s", 10.0))
        self.controller = make_controller(config, robot_name, parameter_set, rotation, mode)
        self.lock = threading.Lock()
        wait_s = float(rospy.get_param("~await_self_state_s", 0.0))
        self.lockstep: Optional[Lockstep] = None
        if wait_s > 0.0:
            self.lockstep = Lockstep(self.lock, ("depth", "imu") if robot_name == "auv"
                                     else ("pose",), wait_s, needs_path=robot_name == "asv")
        self._reported = 0
        self._mode = Mode.TRACKING
        area = rospy.get_param("~area", None)
        if area is not None and isinstance(self.controller, AsvController):
            area = yaml.safe_load(area) if isinstance(area, str) else area
            if not (isinstance(area, list) and len(area) == 4
                    and all(isinstance(v, (int, float)) for v in area)):
                rospy.logfatal("configuration refused: ~area: expected [x0, x1, y0, y1], got %r",
                               area)
                sys.exit(1)
            self.controller.set_area(area)
        # In the lockstep the physics node waits for these two on every frame: published
        # synchronously (queue_size=None) they skip rospy's hand-over to a sender thread per
        # message. On a robot a queue keeps a slow remote subscriber from stalling the controller.
        queue = None if self.lockstep else 10
        self.cmd_pub = rospy.Publisher("cmd_vel", Twist, queue_size=queue)
        self.state_pub = rospy.Publisher("tether_state", TetherState, queue_size=queue)
        self.frame_id = robot.frame(BASE_LINK)
        subs = [rospy.Subscriber("tag_detections", TagDetectionArray, self.on_detections,
                                 queue_size=5, tcp_nodelay=True)]
        if isinstance(self.controller, AuvController):
            subs += [rospy.Subscriber("depth", Depth, self.on_depth, queue_size=10,
                                      tcp_nodelay=True),
                     rospy.Subscriber("imu/data", Imu, self.on_imu, queue_size=10,
                                      tcp_nodelay=True)]
        else:
            subs += [rospy.Subscriber("pose", PoseStamped, self.on_pose, queue_size=10,
                                      tcp_nodelay=True),
                     rospy.Subscriber("goal", PoseStamped, self.on_goal, queue_size=1),
                     rospy.Subscriber("path", Path, self.on_path, queue_size=1)]
        self._subs = subs
        # The watchdog covers detections that stop arriving. In the lockstep they cannot: the
        # physics waits for every frame's answer. There a starved /clock subscriber's clock can
        # jump (rospy keeps one /clock message), and the watchdog then fired between two frames,
        # published a STALE state at a frame's stamp and reset the tether: no watchdog there, as
        # in the in-process loop (caves_sim.closed_loop).
        # It runs on the wall clock in a thread of its own, not as a rospy.Timer: a Timer dies
        # when ROS time moves backwards (a bag replayed with -l, a restarted simulator) or
        # freezes with a stopped /clock, and the safe command must never depend on either.
        rate = rospy.get_param("~watchdog_rate_hz", 10.0)
        if not (isinstance(rate, (int, float)) and 0.0 < rate <= 1000.0):
            rospy.logfatal("configuration refused: ~watchdog_rate_hz: expected a number in "
                           "(0, 1000], got %r", rate)
            sys.exit(1)
        self._watchdog: Optional[threading.Thread] = None
        if not self.lockstep:
            self._watchdog = threading.Thread(target=self._watch, args=(1.0 / rate,),
                                              name="watchdog", daemon=True)
            self._watchdog.start()
        rospy.loginfo("vet_controller for %s (%s, %s gains) ready", robot_name, mode, parameter_set)

    def on_detections(self, msg: TagDetectionArray) -> None:
        detections = [Detection(d.id, [(p.x, p.y) for p in d.corners]) for d in msg.detections]
        stamp = msg.header.stamp.to_sec()
        if self.lockstep:
            self.lockstep.await_clock(stamp, "an image")
        with self.lock:
            if self.lockstep:
                self.lockstep.await_self_state(stamp)
            out = self.controller.on_detections(stamp, rospy.get_time(), msg.image_width,
                                                msg.image_height, detections)
            self.publish(out, msg.header.stamp)

    def _arriving(self, what: str, stamp: float) -> None:
        if self.lockstep:
            self.lockstep.await_clock(stamp, what)

    def _arrived(self, name: str, stamp: float) -> None:
        """Called with the lock held, after the controller has the sample."""
        if self.lockstep:
            self.lockstep.self_state_arrived(name, stamp)

    def _watch(self, period_s: float) -> None:
        """The watchdog's loop: every period (wall), the safe command if detections are stale.
        Nothing it meets ends it but shutdown; a failure is logged and the next period tried."""
        while not rospy.core.is_shutdown_requested():
            time.sleep(period_s)
            try:
                self.on_watchdog()
            except Exception as error:   # noqa: BLE001 - the watchdog must outlive any error
                if not rospy.core.is_shutdown_requested():
                    rospy.logerr_throttle(5.0, "watchdog: %s: %s" % (type(error).__name__, error))

    def on_watchdog(self) -> None:
        with self.lock:
            out = self.controller.on_watchdog(rospy.get_time())
            if out is not None:
                self.publish(out, rospy.Time.now())

    def on_depth(self, msg: Depth) -> None:
        self._arriving("a depth", msg.header.stamp.to_sec())
        with self.lock:
            cast(AuvController, self.controller).on_depth(msg.header.stamp.to_sec(),
                                                          rospy.get_time(), msg.z)
            self._arrived("depth", msg.header.stamp.to_sec())

    def on_imu(self, msg: Imu) -> None:
        self._arriving("an attitude", msg.header.stamp.to_sec())
        q = msg.orientation
        try:
            roll, pitch, yaw = rpy_from_rotation(rotation_from_quaternion(q.x, q.y, q.z, q.w))
        except ValueError:
            roll = pitch = yaw = float("nan")   # rejected and counted by the controller
        with self.lock:
            cast(AuvController, self.controller).on_attitude(msg.header.stamp.to_sec(),
                                                             rospy.get_time(), roll, pitch, yaw)
            self._arrived("imu", msg.header.stamp.to_sec())

    def on_pose(self, msg: PoseStamped) -> None:
        self._arriving("a pose", msg.header.stamp.to_sec())
        try:
            x, y, yaw = _pose2d(msg)
        except ValueError:
            x = y = yaw = float("nan")
        with self.lock:
            cast(AsvController, self.controller).on_pose(msg.header.stamp.to_sec(),
                                                         rospy.get_time(), x, y, yaw)
            self._arrived("pose", msg.header.stamp.to_sec())

    def on_goal(self, msg: PoseStamped) -> None:
        self.on_path_poses([msg])

    def on_path(self, msg: Path) -> None:
        self.on_path_poses(msg.poses)

    def on_path_poses(self, poses) -> None:
        waypoints = []
        for p in poses:
            try:
                waypoints.append(_pose2d(p))
            except ValueError:
                waypoints.append((float("nan"),) * 3)
        assert isinstance(self.controller, AsvController)
        with self.lock:
            self.controller.set_path(waypoints)
            if self.lockstep:
                self.lockstep.path_arrived()

    def _announce(self, mode: Mode) -> None:
        """Log the recovery's phases as they change (a warning when it gives up)."""
        if mode == self._mode:
            return
        if mode == Mode.PREDICTING:
            rospy.loginfo("tag lost: driving to where the other robot is predicted to be")
        elif mode == Mode.SEARCHING:
            rospy.logwarn("tag not found where predicted: searching around the prediction")
        elif mode == Mode.RELEASED and self._mode in (Mode.PREDICTING, Mode.SEARCHING):
            rospy.logwarn("tag not found: recovery gave up, holding station")
        elif mode == Mode.TRACKING and self._mode in (Mode.PREDICTING, Mode.SEARCHING):
            rospy.loginfo("tag re-acquired: back to Algorithm I")
        self._mode = mode

    def publish(self, out: ControlOutput, stamp: rospy.Time) -> None:
        t = out.tether
        state = TetherState()
        state.header.stamp = stamp
        state.header.frame_id = self.frame_id
        state.zone_x, state.zone_y, state.zone = (int(z) for z in zone_of(t))
        state.line_of_sight = t.line_of_sight
        state.time_since_seen_s = min(t.time_since_seen_s, 1e9)
        if t.camera is not None:
            state.error_x, state.error_y = t.camera.error
            state.error_rate_x, state.error_rate_y = t.camera.error_rate
            state.yaw_error = t.camera.yaw_error
            c = state.camera_command
            c.x, c.y, c.z = t.camera.command
        state.body_command = _twist(t.body)
        state.mode = int(t.mode)
        state.rejected_inputs = t.rejected_inputs
        state.last_rejection = t.last_rejection
        self.cmd_pub.publish(_twist(out.command))
        self.state_pub.publish(state)
        self._announce(t.mode)
        if t.rejected_inputs > self._reported:
            self._reported = t.rejected_inputs
            rospy.logwarn_throttle(2.0, "rejected input (%d so far): %s"
                                   % (t.rejected_inputs, t.last_rejection))


def main() -> Optional[ControllerNode]:
    rospy.init_node("vet_controller")
    node = ControllerNode()
    gc.freeze()   # the start-up's objects live for the run: not walked by every full collection
    rospy.spin()
    return node
