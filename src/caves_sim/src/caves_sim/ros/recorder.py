"""The simulated run's bag, written by the physics node itself with the rosbag API.

A separate `rosbag record` drops messages when it falls behind (its subscription queues hold 100
messages, and a lockstep run at 10x real time fills them in a third of a second on a busy
machine). Here nothing can fall behind: what the physics node publishes is written as it is
published, stamped with its frame's instant, and what the robots publish reaches it through
subscriptions whose queues never drop (queue_size=None), in the lockstep before the world moves
on. `./caves run` still checks the result frame by frame (caves_analysis.pairing.check_frames).
"""
import threading
import time
from typing import Callable, Dict, Iterable, List, Optional

import rosbag
import rospy


class RunRecorder:
    def __init__(self, path: str, now: Callable[[], rospy.Time]) -> None:
        """now: the stamp for a message without a header (the frame being answered)."""
        self.bag = rosbag.Bag(path, "w")
        self.now = now
        self.lock = threading.Lock()
        self.latest: Dict[str, float] = {}
        self.subs: List[rospy.Subscriber] = []

    def write(self, topic: str, msg, stamp: Optional[rospy.Time] = None) -> None:
        header = getattr(msg, "header", None)
        if stamp is None:
            stamp = header.stamp if header is not None else self.now()
        with self.lock:
            if self.bag is None:
                return
            self.bag.write(topic, msg, stamp)
            self.latest[topic] = max(self.latest.get(topic, -1.0), stamp.to_sec())

    def subscribe(self, topic: str, msg_type) -> None:
        """Record a topic that the physics node does not otherwise receive."""
        self.subs.append(rospy.Subscriber(topic, msg_type, self._received, topic,
                                          queue_size=None, tcp_nodelay=True))

    def _received(self, msg, topic: str) -> None:
        self.write(topic, msg)

    def connected(self) -> bool:
        return all(s.get_num_connections() > 0 for s in self.subs)

    def await_stamp(self, topics: Iterable[str], stamp: float, timeout_s: float) -> bool:
        """Until each topic has a message stamped at or after ``stamp`` (wall timeout)."""
        topics = list(topics)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                if all(self.latest.get(t, -1.0) >= stamp - 1e-9 for t in topics):
                    return True
            time.sleep(0.005)
        return False

    def close(self) -> None:
        for s in self.subs:
            s.unregister()
        with self.lock:
            if self.bag is not None:
                self.bag.close()
                self.bag = None
