"""The physics side of the lockstep (docs/simulation.md): the robots' answers to each frame. A
robot has answered the frame at t once its tether_state for t (not a watchdog's STALE one) and a
cmd_vel newer than the frame have come; the world moves on then, or after a timeout (counted).
The controller side is caves_control.ros.lockstep."""
import math
import threading
import time
from typing import Callable, Dict, Tuple

import rospy
from geometry_msgs.msg import Twist

from caves_common.config import ROBOTS, VetConfig
from caves_msgs.msg import TetherState

BodyCommand = Tuple[float, ...]   # u on the body axes (caves_common.config.AUV_AXES)
# a shutdown (Ctrl-C, SIGTERM) is seen within this while waiting, not after the whole timeout
WAIT_SLICE_S = 0.1


class Answers:
    def __init__(self, vet: VetConfig, record: Callable[[str, object], None]) -> None:
        """``record(topic, msg)`` keeps what came in for the bag."""
        self._record = record
        self._topic = {r: vet.robot(r).topic for r in ROBOTS}
        self._cond = threading.Condition()
        self._states: Dict[str, TetherState] = {}
        self._commands: Dict[str, BodyCommand] = {r: (0.0,) * 6 for r in ROBOTS}
        self._count = {r: 0 for r in ROBOTS}
        self._answered = {r: -1.0 for r in ROBOTS}

    def on_cmd(self, msg: Twist, robot: str) -> None:
        self._record(self._topic[robot]("cmd_vel"), msg)
        u = (msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.x, msg.angular.y, msg.angular.z)
        with self._cond:
            self._commands[robot] = tuple(v if math.isfinite(v) else 0.0 for v in u)
            self._count[robot] += 1
            self._cond.notify_all()

    def on_state(self, msg: TetherState, robot: str) -> None:
        self._record(self._topic[robot]("tether_state"), msg)
        with self._cond:
            self._states[robot] = msg
            # a watchdog's STALE state is not an answer to a frame: counting it once let the
            # world move on without a controller, which then fell further behind
            if msg.mode != TetherState.STALE:
                self._answered[robot] = max(self._answered[robot], msg.header.stamp.to_sec())
            self._cond.notify_all()

    def states(self) -> Dict[str, TetherState]:
        """Each robot's latest tether_state."""
        with self._cond:
            return dict(self._states)

    def frame(self, stamp: rospy.Time, publish: Callable[[rospy.Time], None],
              timeout_s: float) -> Tuple[Dict[str, BodyCommand], bool]:
        """publish(stamp), then wait until both robots answered that frame: (their commands,
        whether both answered within timeout_s of wall time)."""
        with self._cond:
            counts = dict(self._count)
        publish(stamp)
        t = stamp.to_sec()
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not (ok := all(self._answered[r] >= t - 1e-9 and self._count[r] > counts[r]
                                 for r in ROBOTS)):
                left = deadline - time.monotonic()
                if left <= 0.0 or rospy.is_shutdown():
                    break
                self._cond.wait(min(left, WAIT_SLICE_S))
            return dict(self._commands), ok
