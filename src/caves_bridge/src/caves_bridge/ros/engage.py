"""engage: asks the robot's bridge for its autopilot's external-control mode (OFFBOARD, ALT_HOLD,
MANUAL), then to arm: the operator's step before a run,
which sim.launch fcu:=mavlink takes. Retries while the bridge refuses (e.g. no FCU link yet) and
exits 0 once both succeeded, 1 after ~timeout_s (60)."""
import sys
import time

import rospy
from std_srvs.srv import Trigger


def main() -> None:
    rospy.init_node("engage")
    deadline = time.monotonic() + rospy.get_param("~timeout_s", 60.0)
    for service in ("external_control", "arm"):
        name = rospy.resolve_name(service)
        try:
            rospy.wait_for_service(name, max(0.1, deadline - time.monotonic()))
        except rospy.ROSException:
            rospy.logfatal("engage: no service %s", name)
            sys.exit(1)
        call = rospy.ServiceProxy(name, Trigger)
        while True:
            response = call()
            if response.success:
                rospy.loginfo("engage: %s: %s", name, response.message)
                break
            if time.monotonic() > deadline or rospy.is_shutdown():
                rospy.logfatal("engage: %s refused: %s", name, response.message)
                sys.exit(1)
            rospy.logwarn("engage: %s refused (%s), retrying", name, response.message)
            time.sleep(1.0)
