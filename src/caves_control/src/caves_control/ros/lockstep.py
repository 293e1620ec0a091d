"""The controller's side of the lockstep simulation (~await_self_state_s > 0; on a robot it is
off): the physics node publishes an instant's self-state just before that instant's image, and
waits for every frame's answer. So that arrival order never changes a run, the controller
answers an image only once it holds that instant's self-state (and, S, its path: the latched path
may reach it after the physics), and handles each input only once its own clock has reached the
input's stamp (a starved /clock subscriber fell a second behind on a loaded machine, and the
images then looked stamped in the future). Each wait is bounded (wall clock); one that runs out
is logged, as the frame is then answered without what it waited for."""
import threading
import time
from typing import Dict, Sequence

import rospy


class Lockstep:
    def __init__(self, lock: threading.Lock, inputs: Sequence[str], wait_s: float,
                 needs_path: bool) -> None:
        """``lock``: the one that guards the controller (the waits release it); ``inputs``: the
        robot's self-state inputs; ``needs_path``: S waits for its path before its first answer."""
        self.wait_s = wait_s
        self._arrived = threading.Condition(lock)
        self._stamps: Dict[str, float] = {name: -1.0 for name in inputs}
        self._has_path = not needs_path
        self.timeouts = 0

    def await_clock(self, stamp: float, what: str) -> None:
        """Until the node's clock reaches an input's ``stamp``."""
        clock = rospy.rostime.get_rostime_cond()
        deadline = time.monotonic() + self.wait_s
        with clock:
            while rospy.get_time() < stamp and not rospy.is_shutdown():
                left = deadline - time.monotonic()
                if left <= 0.0:
                    self._timed_out("the clock to reach %s's stamp %.3f" % (what, stamp))
                    return
                clock.wait(min(left, 0.1))

    def await_self_state(self, stamp: float) -> None:
        """With the lock held: until every self-state input (and S's path) is at ``stamp``."""
        if not self._arrived.wait_for(
                lambda: min(self._stamps.values()) >= stamp and self._has_path,
                timeout=self.wait_s):
            self._timed_out("the self-state of the image stamped %.3f" % stamp)

    def self_state_arrived(self, name: str, stamp: float) -> None:
        """With the lock held, once the controller has the sample."""
        self._stamps[name] = max(self._stamps[name], stamp)
        self._arrived.notify_all()

    def path_arrived(self) -> None:
        """With the lock held."""
        self._has_path = True
        self._arrived.notify_all()

    def _timed_out(self, what: str) -> None:
        self.timeouts += 1
        if not rospy.is_shutdown():
            rospy.logwarn_throttle(5.0, "lockstep: waited %.1f s (wall) for %s; answering "
                                   "without it (%d such waits)" % (self.wait_s, what,
                                                                   self.timeouts))
