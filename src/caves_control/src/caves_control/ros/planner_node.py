"""mission_planner: S's waypoints (caves_control.planner) published once as a latched path.

Parameters ~mission ({type: goal, goal: [x, y, yaw]} | {type: waypoints, points: [...]} |
{type: lawnmower, spacing, margin}), ~area ([x_min, x_max, y_min, y_max], for the lawnmower).
Waits for S's first SLAM pose (``pose``) so that the lawnmower starts at the nearest corner.
"""
import sys

import rospy
import yaml
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path

from caves_common.config import MAP_FRAME
from caves_common.frames import quaternion_from_rotation, rotation_from_rpy
from caves_control.planner import mission_waypoints
from caves_control.ros.startup import release_clock


def _structure(value):
    return yaml.safe_load(value) if isinstance(value, str) else value


def main() -> None:
    rospy.init_node("mission_planner")
    # launch files may give these as YAML text (param command=) or as structures
    mission = _structure(rospy.get_param("~mission", {}))
    area = _structure(rospy.get_param("~area", [0.0, 0.0, 0.0, 0.0]))
    first = rospy.wait_for_message("pose", PoseStamped)
    start = (first.pose.position.x, first.pose.position.y)
    try:
        waypoints = mission_waypoints(mission.get("type", ""),
                                      mission.get("points",
                                                  [mission["goal"]] if "goal" in mission else []),
                                      float(mission.get("spacing", 0.0)),
                                      float(mission.get("margin", 0.0)),
                                      area, start)
    except (ValueError, TypeError) as error:
        rospy.logfatal("mission_planner: mission refused: %s", error)
        sys.exit(1)
    path = Path()
    path.header.stamp, path.header.frame_id = rospy.Time.now(), MAP_FRAME
    for x, y, yaw in waypoints:
        p = PoseStamped()
        p.header = path.header
        p.pose.position.x, p.pose.position.y = x, y
        q = p.pose.orientation
        q.x, q.y, q.z, q.w = quaternion_from_rotation(rotation_from_rpy(0.0, 0.0, yaw))
        path.poses.append(p)
    pub = rospy.Publisher("path", Path, queue_size=1, latch=True)
    pub.publish(path)
    rospy.loginfo("mission_planner: %s mission, %d waypoints", mission.get("type"), len(waypoints))
    release_clock()   # latched: no time needed any more
    rospy.spin()
