#!/usr/bin/env python3
"""rostest node: S's vet_controller with SLAM pose, goal and path, its wait-for-U behaviour and
its line-of-sight recovery."""
import math
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Path

from caves_common.frames import image_square as square
from caves_msgs.msg import TagDetectionArray, TetherState

from ros_helpers import (
    Collector,
    await_controller,
    detection_array,
    finite_twist,
    state_for,
)

U_TAG = 1            # the tag U carries (config/vet.yaml auv.tag_id)
CX, CY = 319.5, 239.5
HEADING = math.pi / 2   # S faces world +y


def pose_msg(x: float, y: float, yaw: float, stamp=None) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = stamp or rospy.Time.now()
    msg.header.frame_id = "map"
    msg.pose.position.x, msg.pose.position.y = x, y
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return msg


class AsvControllerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("asv_controller_test")
        cls.det_pub = rospy.Publisher("/mallard/tag_detections", TagDetectionArray, queue_size=100)
        cls.pose_pub = rospy.Publisher("/mallard/pose", PoseStamped, queue_size=10)
        cls.goal_pub = rospy.Publisher("/mallard/goal", PoseStamped, queue_size=1, latch=True)
        cls.path_pub = rospy.Publisher("/mallard/path", Path, queue_size=1, latch=True)
        cls.states = Collector("/mallard/tether_state", TetherState)
        cls.cmds = Collector("/mallard/cmd_vel", Twist)
        cls.timer = rospy.Timer(rospy.Duration(0.02),
                                lambda _e: cls.pose_pub.publish(pose_msg(0.0, 0.0, HEADING)))
        await_controller((cls.det_pub, cls.pose_pub, cls.goal_pub, cls.path_pub), cls.states,
                         cls.cmds)

    @classmethod
    def tearDownClass(cls) -> None:
        cls.timer.shutdown()

    def send(self, tags) -> TetherState:
        stamp = rospy.Time.now()
        self.det_pub.publish(detection_array(stamp, tags))
        self.assertTrue(self.states.wait_for(lambda m: state_for(m, stamp) is not None))
        return state_for(self.states.snapshot(), stamp)

    def await_cmd(self, predicate, tags, what: str) -> Twist:
        """Keeps sending ``tags`` at 30 Hz until the latest cmd_vel satisfies ``predicate``."""
        deadline = rospy.get_time() + 10.0
        while rospy.get_time() < deadline:
            self.send(tags)
            cmds = self.cmds.snapshot()
            if cmds and predicate(cmds[-1]):
                return cmds[-1]
            rospy.rostime.wallsleep(1.0 / 30)
        self.fail("cmd_vel never showed: %s (last %s)" % (what, self.cmds.snapshot()[-1]))

    def test_1_goal_is_followed_in_the_body_frame(self) -> None:
        self.goal_pub.publish(pose_msg(1.0, 0.0, HEADING))
        centred = [(U_TAG, square(CX, CY, 40.0))]
        # goal 1 m along world +x while S faces +y: to S's right, saturated at u_max
        cmd = self.await_cmd(lambda c: abs(c.linear.y + 0.1) < 1e-6, centred, "-0.1 m/s along y")
        self.assertAlmostEqual(cmd.linear.x, 0.0, places=6)
        self.assertEqual(self.send(centred).mode, TetherState.TRACKING)

    def test_2_path_replaces_the_goal(self) -> None:
        path = Path()
        path.header.frame_id = "map"
        path.poses = [pose_msg(0.0, 2.0, HEADING), pose_msg(1.0, 2.0, HEADING)]
        self.path_pub.publish(path)
        # the first waypoint is straight ahead
        cmd = self.await_cmd(lambda c: abs(c.linear.x - 0.1) < 1e-6,
                             [(U_TAG, square(CX, CY, 40.0))], "+0.1 m/s along x")
        self.assertAlmostEqual(cmd.linear.y, 0.0, places=6)

    def test_3_tether_pulls_s_towards_u(self) -> None:
        state = self.send([(U_TAG, square(CX + 200.0, CY, 40.0))])   # U far right in S's image
        self.assertEqual(state.zone_x, TetherState.ELASTIC)
        self.assertGreater(state.body_command.linear.x, 0.0)        # image right = body forward

    def test_4_s_waits_for_u_when_it_loses_it(self) -> None:
        """Lost in the middle of the view: an occlusion, so the recovery waits (PREDICTING with no
        motion) and S holds station where it lost U instead of heading for its waypoint."""
        self.send([(U_TAG, square(CX, CY, 40.0))])
        state = self.send([])
        self.assertEqual(state.mode, TetherState.HOLDING)
        self.await_cmd(lambda c: math.hypot(c.linear.x, c.linear.y) < 0.01, [], "station hold")
        state = self.send([])
        self.assertEqual((state.mode, state.zone), (TetherState.PREDICTING, TetherState.LOST))
        self.assertTrue(all(finite_twist(c) for c in self.cmds.snapshot()))

    def test_5_a_tag_walked_out_of_view_is_followed_and_reacquired(self) -> None:
        """U's tag leaves S's image to the right (S's forward): S keeps driving forward at u_max
        (PREDICTING), and takes up Algorithm I again when the tag is back."""
        for k in range(30):
            self.send([(U_TAG, square(300.0 + 10.0 * k, CY, 90.0))])
            rospy.rostime.wallsleep(1.0 / 30)
        deadline = rospy.get_time() + 10.0
        state = self.send([])
        while state.mode == TetherState.HOLDING and rospy.get_time() < deadline:   # grace period
            rospy.rostime.wallsleep(1.0 / 30)
            state = self.send([])
        self.assertEqual(state.mode, TetherState.PREDICTING)
        self.assertFalse(state.line_of_sight)
        self.assertAlmostEqual(state.body_command.linear.x, 0.1, places=6)   # forward, u_max
        cmd = self.await_cmd(lambda c: abs(c.linear.x - 0.1) < 1e-6, [], "forward at u_max")
        self.assertAlmostEqual(cmd.linear.y, 0.0, places=6)
        back = self.send([(U_TAG, square(580.0, CY, 90.0))])
        self.assertEqual(back.mode, TetherState.TRACKING)
        self.assertEqual((back.error_rate_x, back.error_rate_y), (0.0, 0.0))   # e_dot restarted
        self.assertTrue(all(finite_twist(c) for c in self.cmds.snapshot()))

if __name__ == "__main__":
    rostest.rosrun("caves_tests", "asv_controller", AsvControllerTest)
