"""Helpers for the rostest nodes: collect messages and await conditions (no sleep-and-hope)."""
import math
import threading
import time
from typing import Callable, List, Optional, Sequence, Tuple

import rospy
from geometry_msgs.msg import Twist

from caves_msgs.msg import TagDetectionArray
from caves_sim.ros import messages

Point = Tuple[float, float]


class Collector:
    """Subscribes to a topic and keeps every message; wait_for() awaits a condition on them."""

    def __init__(self, topic: str, msg_type) -> None:
        self.messages: List = []
        self._cond = threading.Condition()
        self._sub = rospy.Subscriber(topic, msg_type, self._on, queue_size=1000)

    def _on(self, msg) -> None:
        with self._cond:
            self.messages.append(msg)
            self._cond.notify_all()

    def wait_for(self, predicate: Callable[[List], bool], timeout: float = 10.0) -> bool:
        # wall seconds: under simulated time the clock may be the test's own to move
        deadline = time.monotonic() + timeout
        with self._cond:
            while not predicate(self.messages):
                left = deadline - time.monotonic()
                if left <= 0 or rospy.is_shutdown():
                    return False
                self._cond.wait(min(left, 0.1))
            return True

    def snapshot(self) -> List:
        with self._cond:
            return list(self.messages)

    def publishers(self) -> int:
        return self._sub.get_num_connections()


def wait_until(condition: Callable[[], bool], timeout: float = 10.0) -> bool:
    """Polls ``condition`` (a connection count, not a message: nothing to wait on) until true."""
    deadline = rospy.get_time() + timeout
    while not condition():
        if rospy.get_time() > deadline or rospy.is_shutdown():
            return False
        rospy.rostime.wallsleep(0.02)
    return True


def wait_connected(pub: rospy.Publisher, timeout: float = 10.0) -> bool:
    return wait_until(lambda: pub.get_num_connections() > 0, timeout)


def wait_connected_subscriber(collector: Collector, timeout: float = 10.0) -> bool:
    """Until some publisher is connected to the collector's subscription."""
    return wait_until(lambda: collector.publishers() > 0, timeout)


def await_controller(publishers: Sequence[rospy.Publisher], states: Collector,
                     cmds: Collector, timeout: float = 20.0) -> None:
    """vet_controller is up: it subscribes to every publisher, and its watchdog output (sent
    before any detection) has reached both our subscriptions."""
    for pub in publishers:
        assert wait_connected(pub, timeout), "vet_controller did not subscribe to %s" % pub.name
    assert states.wait_for(lambda m: len(m) > 0, timeout), "no tether_state at all"
    assert cmds.wait_for(lambda m: len(m) > 0, timeout), "no cmd_vel at all"


def detection_array(stamp: rospy.Time, tags: Sequence[Tuple[int, Sequence[Point]]],
                    width: int = 640, height: int = 480) -> TagDetectionArray:
    return messages.detections(stamp, "camera_optical_frame", width, height, tags)


def finite_twist(t: Twist) -> bool:
    return all(math.isfinite(v) for v in (t.linear.x, t.linear.y, t.linear.z,
                                          t.angular.x, t.angular.y, t.angular.z))


def state_for(states: List, stamp: rospy.Time) -> Optional[object]:
    for s in states:
        if s.header.stamp == stamp:
            return s
    return None
