#!/usr/bin/env python3
"""rostest node: /clock jumps back 10 s; both controllers keep answering, never hold a command
from before the jump, and give the safe command once detections stop (issue 19, item 1).

The test owns simulated time: one thread publishes /clock, the robots' self-state and, while
asked, detections of the partner's tag, every 20 ms of wall time, stamped with its own clock."""
import math
import threading
import time
import unittest
from typing import Optional

import rospy
import rostest
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from caves_common.frames import image_square as square
from caves_msgs.msg import Depth, TagDetectionArray, TetherState

from ros_helpers import Collector, detection_array

TAGS = {"bluerov": 0, "mallard": 1}   # the partner's tag each robot sees (config/vet.yaml)
EDGE = (600.0, 239.5)                  # far off-centre: the danger zone, a u_max command
CENTRE = (319.5, 239.5)
JUMP_S = 10.0


class ClockJumpTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("clock_jump_test")
        cls.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
        cls.depth_pub = rospy.Publisher("/bluerov/depth", Depth, queue_size=10)
        cls.imu_pub = rospy.Publisher("/bluerov/imu/data", Imu, queue_size=10)
        cls.pose_pub = rospy.Publisher("/mallard/pose", PoseStamped, queue_size=10)
        goal = rospy.Publisher("/mallard/path", Path, queue_size=1, latch=True)
        cls.det_pub = {ns: rospy.Publisher("/%s/tag_detections" % ns, TagDetectionArray,
                                           queue_size=100) for ns in TAGS}
        cls.states = {ns: Collector("/%s/tether_state" % ns, TetherState) for ns in TAGS}
        cls.cmds = {ns: Collector("/%s/cmd_vel" % ns, Twist) for ns in TAGS}
        cls.lock = threading.Lock()
        cls.t = 100.0
        cls.tag: Optional[tuple] = None          # where the partner's tag is seen, None: unseen
        cls.running = True
        cls.ticker = threading.Thread(target=cls.tick, daemon=True)
        cls.ticker.start()
        path = Path()
        path.header.frame_id = "map"
        pose = PoseStamped()
        pose.header.frame_id = "map"
        pose.pose.position.x, pose.pose.orientation.w = 1.0, 1.0
        path.poses = [pose]
        goal.publish(path)
        for ns in TAGS:   # each controller is up: its watchdog's answer reached us
            assert cls.states[ns].wait_for(lambda m: len(m) > 0, 30.0), "no %s state" % ns
            assert cls.cmds[ns].wait_for(lambda m: len(m) > 0, 30.0), "no %s cmd_vel" % ns
            assert cls.det_pub[ns].get_num_connections() > 0 or cls._await_subscriber(ns)

    @classmethod
    def _await_subscriber(cls, ns: str) -> bool:
        deadline = time.monotonic() + 20.0
        while cls.det_pub[ns].get_num_connections() == 0:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.02)
        return True

    @classmethod
    def tearDownClass(cls) -> None:
        cls.running = False
        cls.ticker.join()

    @classmethod
    def tick(cls) -> None:
        while cls.running and not rospy.is_shutdown():
            with cls.lock:
                cls.t += 0.02
                stamp = rospy.Time.from_sec(cls.t)
                tag = cls.tag
            cls.clock_pub.publish(Clock(clock=stamp))
            depth = Depth()
            depth.header.stamp, depth.z = stamp, -1.0
            imu = Imu()
            imu.header.stamp, imu.orientation.w = stamp, 1.0
            pose = PoseStamped()
            pose.header.stamp, pose.header.frame_id = stamp, "map"
            pose.pose.orientation.w = 1.0
            cls.depth_pub.publish(depth)
            cls.imu_pub.publish(imu)
            cls.pose_pub.publish(pose)
            if tag is not None:
                for ns, tag_id in TAGS.items():
                    cls.det_pub[ns].publish(detection_array(stamp, [(tag_id,
                                                                      square(*tag, 40.0))]))
            time.sleep(0.02)

    def see(self, where: Optional[tuple]) -> None:
        with self.lock:
            type(self).tag = where

    def await_states(self, ns: str, predicate, timeout_s: float = 10.0, since: int = 0) -> bool:
        """Until a state (the since-th on) satisfies predicate."""
        return self.states[ns].wait_for(lambda m: any(predicate(s) for s in m[since:]),
                                        timeout_s)

    def last_states(self, ns: str) -> str:
        return "; ".join("%.2f mode %d x %.3f (%s)" % (s.header.stamp.to_sec(), s.mode,
                                                        s.body_command.linear.x, s.last_rejection)
                         for s in self.states[ns].snapshot()[-5:])

    def test_1_safe_command_after_a_jump_back_without_detections(self) -> None:
        """The watchdog outlives the jump: detections stop at the jump, and within 3 s each
        robot publishes STALE with a zero tether term (it used to publish nothing at all)."""
        self.see(EDGE)
        for ns in TAGS:   # tracking, pulled at full speed
            self.assertTrue(self.await_states(ns, lambda s: s.mode == TetherState.TRACKING
                                              and abs(s.body_command.linear.x) > 0.05),
                            "%s: %s" % (ns, self.last_states(ns)))
        with self.lock:
            type(self).tag = None
            type(self).t -= JUMP_S
            states = {ns: len(self.states[ns].snapshot()) for ns in TAGS}
            counts = {ns: len(self.cmds[ns].snapshot()) for ns in TAGS}
        for ns in TAGS:
            self.assertTrue(self.await_states(
                ns, lambda s: s.mode == TetherState.STALE
                and s.body_command.linear.x == 0.0 and s.body_command.linear.y == 0.0
                and s.body_command.angular.z == 0.0, timeout_s=3.0, since=states[ns]),
                "%s: no STALE state within 3 s of the jump" % ns)
            self.assertTrue(self.cmds[ns].wait_for(lambda m: len(m) > counts[ns], 3.0))
        u = self.cmds["bluerov"].snapshot()[-1]
        self.assertEqual((u.linear.x, u.linear.y, u.angular.z), (0.0, 0.0, 0.0))

    def test_2_detections_after_a_jump_back_are_followed_at_once(self) -> None:
        """Full-speed tracking, then the clock back 10 s and the tag centred: the first arrays
        after the jump are tracked (no 'stamp went backwards', no held u_max command)."""
        self.see(EDGE)
        for ns in TAGS:
            self.assertTrue(self.await_states(ns, lambda s: s.mode == TetherState.TRACKING
                                              and abs(s.body_command.linear.x) > 0.05))
        with self.lock:
            type(self).t -= JUMP_S
            type(self).tag = CENTRE
            after = self.t
            states = {ns: len(self.states[ns].snapshot()) for ns in TAGS}
        for ns in TAGS:
            self.assertTrue(self.await_states(
                ns, lambda s: s.header.stamp.to_sec() > after + 0.3 and
                s.mode == TetherState.TRACKING, timeout_s=5.0, since=states[ns]),
                "%s: not tracking" % ns)
            later = [s for s in self.states[ns].snapshot()[states[ns]:]
                     if s.mode != TetherState.STALE]
            self.assertTrue(later)
            self.assertFalse([s for s in later if s.mode == TetherState.HOLDING],
                             "%s held a command from before the jump" % ns)
            self.assertFalse([s for s in later if "backwards" in s.last_rejection
                              and "resynchronised" not in s.last_rejection])
            self.assertTrue(all(abs(s.body_command.linear.x) < 0.05 for s in later),
                            "%s: a command from before the jump" % ns)
            self.assertTrue(all(math.isfinite(s.error_x) for s in later))
        self.see(None)


if __name__ == "__main__":
    rostest.rosrun("caves_tests", "clock_jump", ClockJumpTest)
