"""How the physics node stands in for the robots' autopilots (~fcu):
  - ros: there are none. The physics publishes U's depth and IMU itself and takes both robots'
    cmd_vel in lockstep, frame by frame (caves_sim.ros.lockstep), as fast as the loop allows;
  - mavlink: a fake autopilot per robot (caves_sim.fcu) that each robot's bridge flies over UDP.
    The run is in real time, starts once both are armed in their external-control mode, and
    U's depth and IMU come from its bridge.
The node asks its mode the same questions every frame; only the answers differ."""
from typing import Any, Callable, Dict, List, Mapping, Tuple

import rospy
from geometry_msgs.msg import Twist
from sensor_msgs.msg import Imu

from caves_bridge.fakes import FAKES
from caves_common.config import BASE_LINK, ROBOTS, VetConfig
from caves_common.validation import ConfigError
from caves_msgs.msg import Depth
from caves_sim.fcu import SimulatedFcus
from caves_sim.ros import messages
from caves_sim.ros.lockstep import Answers
from caves_sim.world import Sensors, World

Send = Callable[[rospy.Publisher, Any, rospy.Time], None]
Publish = Callable[[rospy.Time], None]


class LockstepFcus:
    """~fcu:=ros."""
    real_time = False       # unless ~real_time asks for it
    takes_cmd_vel = True    # the node subscribes both robots' cmd_vel into Answers

    def __init__(self, vet: VetConfig, answers: Answers, timeout_s: float) -> None:
        auv = vet.robot("auv")
        self._answers, self._timeout_s = answers, timeout_s
        self._base_link = auv.frame(BASE_LINK)
        # synchronous, as the node's other publishers (caves_sim.ros.physics_node)
        self._depth = rospy.Publisher(auv.topic("depth"), Depth, queue_size=None)
        self._imu = rospy.Publisher(auv.topic("imu/data"), Imu, queue_size=None)
        self.sensor_publishers = (self._depth, self._imu)   # U's lockstep self-state

    def connected(self, world: World) -> bool:
        return self._depth.get_num_connections() > 0

    def poll(self, world: World) -> None:
        pass

    def publish_sensors(self, send: Send, stamp: rospy.Time, sensors: Sensors) -> None:
        send(self._depth, messages.depth(stamp, self._base_link, sensors.auv_depth), stamp)
        send(self._imu, messages.imu(stamp, self._base_link, sensors.auv_attitude), stamp)

    def step(self, world: World, stamp: rospy.Time, publish: Publish) -> Tuple[Dict, bool]:
        """The frame published and answered: (commands, whether both robots answered)."""
        commands, answered = self._answers.frame(stamp, publish, self._timeout_s)
        if not answered:
            rospy.logwarn_throttle(5.0, "physics: frame at %.3f s not answered by both "
                                   "controllers within %.1f s" % (stamp.to_sec(), self._timeout_s))
        return commands, answered

    def recorded(self, vet: VetConfig) -> List[Tuple[str, type]]:
        """What the bag needs beyond what the node publishes or subscribes: nothing."""
        return []

    def result(self) -> Dict[str, object]:
        return {}

    def close(self) -> None:
        pass


class MavlinkFcus:
    """~fcu:=mavlink."""
    real_time = True
    takes_cmd_vel = False   # the bridges take it
    sensor_publishers = ()  # U's bridge publishes them

    def __init__(self, urls: Mapping[str, str], autopilots: Mapping[str, str]) -> None:
        self._fcus = SimulatedFcus(urls, autopilots)

    def connected(self, world: World) -> bool:
        self._fcus.poll(world)
        return self._fcus.engaged()

    def poll(self, world: World) -> None:
        self._fcus.poll(world)

    def publish_sensors(self, send: Send, stamp: rospy.Time, sensors: Sensors) -> None:
        pass   # U's bridge publishes them from its autopilot's MAVLink

    def step(self, world: World, stamp: rospy.Time, publish: Publish) -> Tuple[Dict, bool]:
        """The latest setpoints, no lockstep: the frame never waits."""
        self._fcus.poll(world)
        publish(stamp)
        return self._fcus.commands(), True

    def recorded(self, vet: VetConfig) -> List[Tuple[str, type]]:
        """The robots' commands and U's sensors, which the bridges publish."""
        auv = vet.robot("auv")
        return [(vet.robot(r).topic("cmd_vel"), Twist) for r in ROBOTS] + \
            [(auv.topic("depth"), Depth), (auv.topic("imu/data"), Imu)]

    def result(self) -> Dict[str, object]:
        return {"fcu_inactive_frames": dict(self._fcus.inactive_frames),
                "fcu_ignored_setpoints": {r: f.ignored for r, f in self._fcus.fakes.items()},
                "autopilots": dict(self._fcus.autopilots)}

    def close(self) -> None:
        self._fcus.close()


def fcu_mode(fcu: Any, urls: Any, autopilots: Any, vet: VetConfig, answers: Answers,
             timeout_s: float):
    """The mode ~fcu names, its parameters checked (ConfigError naming the one refused)."""
    if fcu == "ros":
        return LockstepFcus(vet, answers, timeout_s)
    if fcu != "mavlink":
        raise ConfigError("~fcu must be ros or mavlink, got %r" % (fcu,))
    if not isinstance(urls, dict) or set(urls) != set(ROBOTS):
        raise ConfigError("~fcu_urls must map auv and asv to MAVLink URLs, got %r" % (urls,))
    if not isinstance(autopilots, dict) or set(autopilots) != set(ROBOTS) \
            or not set(autopilots.values()) <= set(FAKES):
        raise ConfigError("~autopilots must map auv and asv to one of %s, got %r"
                          % (", ".join(sorted(FAKES)), autopilots))
    return MavlinkFcus(urls, autopilots)
