"""fcu_bridge: one robot's link to its autopilot, in the robot's namespace (caves_bridge.bridge).

Subscribes  cmd_vel (geometry_msgs/Twist, body FLU, REP 103)
Publishes   imu/data (sensor_msgs/Imu: orientation and body rates from ATTITUDE, FLU in ENU),
            depth (caves_msgs/Depth from SCALED_PRESSURE or SCALED_PRESSURE2),
            /diagnostics (link, mode, armed, counters) at 1 Hz and on link changes
Services    arm, disarm, external_control (std_srvs/Trigger; the profile's mode: OFFBOARD,
            ALT_HOLD or MANUAL): blocking until the FCU acknowledges and its heartbeat shows the
            change, or refused with the reason (the ack and what the FCU said)
Parameters  ~fcu_url (udpin:HOST:PORT | udpout:HOST:PORT | tcp:HOST:PORT | /dev/tty...[:BAUD]),
            ~baud (921600), ~robot (auv | asv: u_max from ~vet), ~vet (config/vet.yaml),
            ~bridge (config/bridge.yaml), ~autopilot (a profile of caves_bridge.profiles; '':
            the file's)
"""
import sys
import time
from typing import Optional

import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from sensor_msgs.msg import Imu
from std_srvs.srv import Trigger, TriggerResponse

from caves_bridge.bridge import FcuBridge
from caves_bridge.bridge_config import parse_bridge_config
from caves_bridge.command_gate import CommandGate
from caves_common.config import BASE_LINK, ConfigError, parse_config
from caves_common.frames import quaternion_from_rotation, rotation_from_rpy
from caves_msgs.msg import Depth

LEVELS = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN, "error": DiagnosticStatus.ERROR}
LOG = {"info": rospy.loginfo, "warn": rospy.logwarn, "error": rospy.logerr}


class BridgeNode:
    def __init__(self) -> None:
        try:
            if not rospy.has_param("~vet") or not rospy.has_param("~bridge"):
                raise ConfigError("~vet and ~bridge: load config/vet.yaml and config/bridge.yaml")
            if not rospy.has_param("~fcu_url"):
                raise ConfigError("~fcu_url: missing "
                                  "(e.g. udpin:0.0.0.0:14540 or /dev/ttyAMA0:921600)")
            config = parse_bridge_config(rospy.get_param("~bridge"), rospy.get_param("~fcu_url"),
                                         rospy.get_param("~baud", 921600),
                                         rospy.get_param("~autopilot", ""),
                                         rospy.get_param("~robot", ""))
            robot = parse_config(rospy.get_param("~vet")).robot(rospy.get_param("~robot", ""))
            robot.check_namespace(rospy.get_namespace(), "the bridge runs in")
        except ConfigError as error:
            rospy.logfatal("configuration refused: %s", error)
            sys.exit(1)
        self.base_link = robot.frame(BASE_LINK)
        self.name = "%s: FCU link" % rospy.get_name().lstrip("/")
        self.gate = CommandGate(robot.u_max, config.cmd_vel_timeout_s)
        self.imu_pub = rospy.Publisher("imu/data", Imu, queue_size=10)
        self.depth_pub = rospy.Publisher("depth", Depth, queue_size=10)
        self.diag_pub = rospy.Publisher("/diagnostics", DiagnosticArray, queue_size=10)
        self.bridge = FcuBridge(config, self.gate, self.log, self.on_attitude, self.on_depth)
        self.link_state: Optional[str] = None
        rospy.Subscriber("cmd_vel", Twist, self.on_cmd, queue_size=10, tcp_nodelay=True)
        rospy.Service("arm", Trigger, lambda _r: TriggerResponse(*self.bridge.set_armed(True)))
        rospy.Service("disarm", Trigger, lambda _r: TriggerResponse(*self.bridge.set_armed(False)))
        rospy.Service("external_control", Trigger,
                      lambda _r: TriggerResponse(*self.bridge.external_control()))
        rospy.loginfo("fcu_bridge: %s, autopilot %s, control messages at %.0f Hz",
                      config.fcu_url, config.autopilot, config.setpoint_rate_hz)

    def log(self, level: str, message: str) -> None:
        LOG[level]("fcu_bridge: %s", message)

    def on_cmd(self, msg: Twist) -> None:
        self.gate.receive((msg.linear.x, msg.linear.y, msg.linear.z,
                           msg.angular.x, msg.angular.y, msg.angular.z), time.monotonic())

    def on_attitude(self, rpy, rates) -> None:
        imu = Imu()
        imu.header.stamp, imu.header.frame_id = rospy.Time.now(), self.base_link
        q = imu.orientation
        q.x, q.y, q.z, q.w = quaternion_from_rotation(rotation_from_rpy(*rpy))
        v = imu.angular_velocity
        v.x, v.y, v.z = rates
        imu.linear_acceleration_covariance[0] = -1.0   # ATTITUDE has no accelerations
        self.imu_pub.publish(imu)

    def on_depth(self, z: float) -> None:
        msg = Depth()
        msg.header.stamp, msg.header.frame_id, msg.z = rospy.Time.now(), self.base_link, z
        self.depth_pub.publish(msg)

    def publish_diagnostics(self) -> None:
        level, summary, values = self.bridge.status()
        status = DiagnosticStatus(level=LEVELS[level], name=self.name, message=summary,
                                  hardware_id=values["fcu_url"],
                                  values=[KeyValue(k, v) for k, v in values.items()])
        array = DiagnosticArray(status=[status])
        array.header.stamp = rospy.Time.now()
        self.diag_pub.publish(array)

    def spin(self) -> None:
        next_diagnostics = 0.0
        while not rospy.is_shutdown():
            self.bridge.spin_once(0.01)
            now = time.monotonic()
            if now >= next_diagnostics or self.bridge.link.state != self.link_state:
                self.link_state = self.bridge.link.state
                next_diagnostics = now + 1.0
                self.publish_diagnostics()
        self.bridge.close()


def main() -> None:
    rospy.init_node("fcu_bridge")
    node = BridgeNode()
    node.spin()
