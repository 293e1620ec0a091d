#!/usr/bin/env python3
"""rostest node: mounting_tf and mission_planner do their start-up work under simulated time, then
leave /clock (caves_control.ros.startup.release_clock); their latched outputs stay available."""
import threading
import time
import unittest

import rosgraph
import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rosgraph_msgs.msg import Clock
from tf2_msgs.msg import TFMessage

from ros_helpers import Collector

NODES = ("/mallard/mounting_tf", "/mallard/mission_planner")


def clock_subscribers():
    _, subscribers, _ = rosgraph.Master(rospy.get_name()).getSystemState()
    return next((set(nodes) for topic, nodes in subscribers if topic == "/clock"), set())


class SimClockTest(unittest.TestCase):
    def setUp(self) -> None:
        rospy.init_node("sim_clock_test")
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
        self.pose_pub = rospy.Publisher("/mallard/pose", PoseStamped, queue_size=10)
        self.running = True
        self.ticker = threading.Thread(target=self.tick, daemon=True)
        self.ticker.start()

    def tearDown(self) -> None:
        self.running = False
        self.ticker.join()

    def tick(self) -> None:
        """Simulated time at about real time, and S's pose for the planner's start."""
        t = 0.0
        while self.running and not rospy.is_shutdown():
            t += 0.001
            stamp = rospy.Time.from_sec(t)
            self.clock_pub.publish(Clock(clock=stamp))
            pose = PoseStamped()
            pose.header.stamp, pose.header.frame_id = stamp, "map"
            pose.pose.orientation.w = 1.0
            self.pose_pub.publish(pose)
            time.sleep(0.001)

    def await_wall(self, predicate, timeout_s: float = 20.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if predicate():
                return True
            time.sleep(0.05)
        return predicate()

    def test_start_up_nodes_leave_the_clock_and_keep_their_latched_outputs(self) -> None:
        paths = Collector("/mallard/path", Path)
        self.assertTrue(paths.wait_for(lambda m: len(m) > 0, timeout=20.0), "no path")
        self.assertEqual(len(paths.snapshot()[0].poses), 1)
        self.assertTrue(self.await_wall(lambda: not clock_subscribers() & set(NODES)),
                        "still on /clock: %s" % sorted(clock_subscribers() & set(NODES)))
        self.assertIn(rospy.get_name(), clock_subscribers())   # the master's list is read right
        # a subscriber that comes later still gets the latched mountings and path
        mountings = Collector("/tf_static", TFMessage)
        self.assertTrue(mountings.wait_for(
            lambda m: {t.child_frame_id for msg in m for t in msg.transforms}
            >= {"mallard/camera_optical_frame", "mallard/tag"}, timeout=10.0))
        late_paths = Collector("/mallard/path", Path)
        self.assertTrue(late_paths.wait_for(lambda m: len(m) > 0, timeout=10.0))


if __name__ == "__main__":
    rostest.rosrun("caves_tests", "sim_clock", SimClockTest)
