#!/usr/bin/env python3
"""rostest node: U's vet_controller against scripted detections, depth and IMU."""
import math
import threading
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist
from sensor_msgs.msg import Imu

from caves_common.frames import image_square as square
from caves_msgs.msg import Depth, TagDetectionArray, TetherState

from ros_helpers import (
    Collector,
    await_controller,
    detection_array,
    finite_twist,
    state_for,
)

S_TAG = 0            # the tag S carries (config/vet.yaml asv.tag_id)
DEPTH = -0.9         # 0.1 m above the set-point: E^U asks for 0.5 * -0.1 = -0.05 m/s
CX, CY = 319.5, 239.5


class AuvControllerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("auv_controller_test")
        cls.det_pub = rospy.Publisher("/bluerov/tag_detections", TagDetectionArray, queue_size=100)
        cls.depth_pub = rospy.Publisher("/bluerov/depth", Depth, queue_size=10)
        cls.imu_pub = rospy.Publisher("/bluerov/imu/data", Imu, queue_size=10)
        cls.states = Collector("/bluerov/tether_state", TetherState)
        cls.cmds = Collector("/bluerov/cmd_vel", Twist)
        cls.self_state = threading.Event()
        cls.self_state.set()
        cls.timer = rospy.Timer(rospy.Duration(0.02), cls._publish_self_state)
        await_controller((cls.det_pub, cls.depth_pub, cls.imu_pub), cls.states, cls.cmds)

    @classmethod
    def tearDownClass(cls) -> None:
        cls.timer.shutdown()

    @classmethod
    def _publish_self_state(cls, _event) -> None:
        if not cls.self_state.is_set():
            return
        now = rospy.Time.now()
        depth = Depth()
        depth.header.stamp, depth.z = now, DEPTH
        imu = Imu()
        imu.header.stamp = now
        imu.orientation.w = 1.0
        cls.depth_pub.publish(depth)
        cls.imu_pub.publish(imu)

    def send(self, tags, stamp=None) -> rospy.Time:
        stamp = stamp or rospy.Time.now()
        self.det_pub.publish(detection_array(stamp, tags))
        return stamp

    def reply(self, stamp: rospy.Time) -> TetherState:
        self.assertTrue(self.states.wait_for(lambda m: state_for(m, stamp) is not None),
                        "no tether_state for stamp %s" % stamp)
        return state_for(self.states.snapshot(), stamp)

    def test_1_values_and_rate(self) -> None:
        rate = rospy.Rate(30)
        stamps = []
        for _ in range(30):
            stamps.append(self.send([(S_TAG, square(CX + 10.0, CY, 40.0))]))
            rate.sleep()
        answered = [self.reply(s) for s in stamps]
        self.assertEqual(len(answered), 30)   # every detection array answered, stamp kept
        last = answered[-1]
        self.assertEqual(last.mode, TetherState.TRACKING)
        self.assertTrue(last.line_of_sight)
        self.assertEqual((last.zone_x, last.zone_y, last.zone), (TetherState.SAFE,) * 3)
        self.assertAlmostEqual(last.error_x, 10.0 / 320.0, places=6)
        # the tag right of centre means S is ahead of U: +x in U's body frame
        self.assertAlmostEqual(last.body_command.linear.x, 0.5 * 10.0 / 320.0, places=6)
        # cmd_vel travels on its own connection: await the one for the last array
        expected_x = 0.5 * 10.0 / 320.0
        self.assertTrue(self.cmds.wait_for(lambda m: abs(m[-1].linear.x - expected_x) < 1e-9))
        cmd = self.cmds.snapshot()[-1]
        self.assertAlmostEqual(cmd.linear.y, 0.0, places=6)
        self.assertAlmostEqual(cmd.linear.z, 0.5 * (-1.0 - DEPTH), places=3)
        # commands come at the detection rate: the stamps' spacing is the camera's
        span = (stamps[-1] - stamps[0]).to_sec()
        self.assertGreater(span, 0.8)

    def test_2_danger_zone_full_speed(self) -> None:
        state = self.reply(self.send([(S_TAG, square(CX, CY - 200.0, 40.0))]))
        self.assertEqual(state.zone_y, TetherState.DANGER)
        # tag near the image top = S to U's right: full speed to the right
        self.assertAlmostEqual(state.body_command.linear.y, -0.1, places=6)

    def test_3_bad_inputs_are_counted_and_never_nan(self) -> None:
        before = self.reply(self.send([(S_TAG, square(CX, CY, 40.0))])).rejected_inputs
        nan = float("nan")
        bad = [
            [(S_TAG, [(nan, 1.0), (2.0, 2.0), (3.0, 3.0), (1.0, 3.0)])],
            [(S_TAG, [(math.inf, 1.0), (2.0, 2.0), (3.0, 3.0), (1.0, 3.0)])],
            [(S_TAG, square(700.0, 240.0, 40.0))],
            [(42, square(CX, CY, 40.0))],
            [(S_TAG, [(10.0, 10.0)] * 4)],
        ]
        for i, tags in enumerate(bad, start=1):
            state = self.reply(self.send(tags))
            self.assertEqual(state.rejected_inputs, before + i, state.last_rejection)
            self.assertFalse(state.line_of_sight)
        empty = self.reply(self.send([]))
        self.assertEqual(empty.rejected_inputs, before + len(bad))   # no tag is not an error
        good = self.send([(S_TAG, square(CX, CY, 40.0))])
        self.reply(good)
        n = len(self.states.snapshot())
        self.det_pub.publish(detection_array(good - rospy.Duration(1.0),
                                             [(S_TAG, square(CX, CY, 40))]))
        self.assertTrue(self.states.wait_for(
            lambda m: len(m) > n and "backwards" in m[-1].last_rejection))
        self.assertTrue(all(finite_twist(c) for c in self.cmds.snapshot()))

    def test_4_stale_detections_give_the_safe_command(self) -> None:
        self.reply(self.send([(S_TAG, square(CX + 100.0, CY, 40.0))]))
        self.assertTrue(self.states.wait_for(lambda m: m[-1].mode == TetherState.STALE, 5.0))
        self.assertTrue(self.cmds.wait_for(
            lambda m: (m[-1].linear.x, m[-1].linear.y, m[-1].angular.z) == (0.0, 0.0, 0.0), 5.0))
        cmd = self.cmds.snapshot()[-1]
        self.assertAlmostEqual(cmd.linear.z, 0.5 * (-1.0 - DEPTH), places=3)   # depth still held

    def test_5_missing_self_state_is_reported_and_zeroed(self) -> None:
        self.self_state.clear()
        ok = self.states.wait_for(lambda m: "missing self-state" in m[-1].last_rejection, 5.0)
        self.assertTrue(ok)
        self.assertTrue(self.cmds.wait_for(lambda m: m[-1].linear.z == 0.0, 5.0))
        self.self_state.set()


    def test_6_a_future_stamped_array_is_refused_and_does_not_latch(self) -> None:
        """One array stamped 5 s ahead (or at 4e9 s): refused itself; the arrays after it are
        used."""
        for future_of in (lambda now: now + rospy.Duration(5.0),
                          lambda _now: rospy.Time(4000000000)):
            self.reply(self.send([(S_TAG, square(CX, CY - 200.0, 40.0))]))   # full speed right
            n = len(self.states.snapshot())
            future = future_of(rospy.Time.now())
            self.det_pub.publish(detection_array(future, [(S_TAG, square(CX, CY, 40.0))]))
            self.assertTrue(self.states.wait_for(
                lambda m: len(m) > n and "stamp in the future" in m[-1].last_rejection))
            state = self.reply(self.send([(S_TAG, square(CX, CY, 40.0))]))   # centred
            self.assertEqual(state.mode, TetherState.TRACKING)
            self.assertAlmostEqual(state.body_command.linear.y, 0.0, places=6)
        self.assertTrue(all(finite_twist(c) for c in self.cmds.snapshot()))


if __name__ == "__main__":
    rostest.rosrun("caves_tests", "auv_controller", AuvControllerTest)
