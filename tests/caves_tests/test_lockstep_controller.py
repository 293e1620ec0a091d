#!/usr/bin/env python3
"""rostest node: in the lockstep, U's controller answers an image only once its own clock and its
self-state have reached the image's stamp, whatever order they arrive in (this node plays the
physics node and sends them out of order)."""
import time
import unittest

import rospy
import rostest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from caves_common.frames import image_square as square
from caves_msgs.msg import Depth, TagDetectionArray, TetherState

from ros_helpers import Collector, detection_array

S_TAG = 0   # the tag S carries (config/vet.yaml asv.tag_id)


def at(messages, stamp):
    return [m for m in messages if m.header.stamp == stamp]


def stamps(messages):
    return [(m.header.stamp.to_sec(), m.mode, m.last_rejection) for m in messages]


class LockstepControllerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("lockstep_controller_test")
        # latched, for late joiners
        cls.clock = rospy.Publisher("/clock", Clock, queue_size=None, latch=True)
        cls.det = rospy.Publisher("/bluerov/tag_detections", TagDetectionArray, queue_size=None)
        cls.depth = rospy.Publisher("/bluerov/depth", Depth, queue_size=None)
        cls.imu = rospy.Publisher("/bluerov/imu/data", Imu, queue_size=None)
        cls.states = Collector("/bluerov/tether_state", TetherState)
        deadline = time.monotonic() + 30.0
        while not all(p.get_num_connections() > 0
                      for p in (cls.clock, cls.det, cls.depth, cls.imu)) \
                or cls.states.publishers() == 0:
            assert time.monotonic() < deadline, "vet_controller did not subscribe"
            time.sleep(0.02)
        # A first frame, in order, sent again every half second until it is answered: now and
        # then (in about 4 % of the runs, and in 2 of 2 fresh clones' make test on 2026-12-17)
        # the first frame after start-up was never answered, every connection up and nothing
        # logged, while the second case a second later passed; the cause is not found. The
        # cases below then start from a controller that has answered.
        first = rospy.Time(1)
        while True:
            cls.set_clock(first)
            cls.self_state(first)
            cls.image(first)
            if cls.states.wait_for(lambda m: at(m, first), 0.5):
                break
            assert time.monotonic() < deadline, "vet_controller answered no frame"

    @classmethod
    def set_clock(cls, t: rospy.Time) -> None:
        cls.clock.publish(Clock(clock=t))

    @classmethod
    def self_state(cls, t: rospy.Time) -> None:
        depth, imu = Depth(), Imu()
        depth.header.stamp, depth.z = t, -1.0
        imu.header.stamp, imu.orientation.w = t, 1.0
        cls.depth.publish(depth)
        cls.imu.publish(imu)

    @classmethod
    def image(cls, t: rospy.Time) -> None:
        cls.det.publish(detection_array(t, [(S_TAG, square(319.5, 239.5, 60.0))]))

    def answered(self, t: rospy.Time, timeout: float) -> bool:
        return self.states.wait_for(lambda m: at(m, t), timeout)

    def held_until(self, t: rospy.Time, release, why: str) -> list:
        """The frame at t is not answered while held back (``why``), and once ``release()`` is:
        the states stamped t."""
        self.assertFalse(self.answered(t, 1.0), "answered before " + why)
        release()
        self.assertTrue(self.answered(t, 10.0), "frame %s not answered; states at %s"
                        % (t.to_sec(), stamps(self.states.snapshot())))
        return at(self.states.snapshot(), t)

    def test_an_image_ahead_of_the_clock_is_answered_once_the_clock_reaches_it(self) -> None:
        t0 = rospy.Time(10)
        self.set_clock(t0)
        self.self_state(t0)
        self.image(t0)
        self.assertTrue(self.answered(t0, 20.0),
                        "frame t0 not answered; states at %s" % stamps(self.states.snapshot()))
        before = at(self.states.snapshot(), t0)[0].rejected_inputs
        # the next image 2 s ahead of the node's clock (beyond the 1 s a stamp may lead it), its
        # self-state before it: not answered while the clock lags ...
        t1 = rospy.Time(12)
        self.self_state(t1)
        self.image(t1)
        # ... and answered, accepted, once it has; the clock's 2 s jump fired no watchdog (which
        # would have published a STALE state at t1 as well and reset the tether)
        states = self.held_until(t1, lambda: self.set_clock(t1),
                                 "the node's clock reached the image")
        self.assertEqual(len(states), 1, [(s.mode, s.last_rejection) for s in states])
        self.assertEqual(states[0].rejected_inputs, before, states[0].last_rejection)
        self.assertEqual(states[0].mode, TetherState.TRACKING)
        self.assertTrue(states[0].line_of_sight)

    def test_an_image_before_its_self_state_waits_for_it(self) -> None:
        t2 = rospy.Time(20)
        self.set_clock(t2)
        self.image(t2)
        states = self.held_until(t2, lambda: self.self_state(t2),
                                 "the self-state of the image's instant")
        self.assertEqual(len(states), 1)
        self.assertEqual(states[0].mode, TetherState.TRACKING, states[0].last_rejection)


if __name__ == "__main__":
    rostest.rosrun("caves_tests", "lockstep_controller", LockstepControllerTest)
