"""mounting_tf: publishes one robot's camera and tag mountings from config as static tf2 transforms
(<ns>/base_link -> <ns>/camera_optical_frame and <ns>/base_link -> <ns>/tag)."""
import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped

from caves_common.config import BASE_LINK, CAMERA_FRAME, TAG_FRAME
from caves_common.frames import Pose, quaternion_from_rotation
from caves_control.ros.startup import load_validated_config, release_clock


def transform(parent: str, child: str, pose: Pose) -> TransformStamped:
    msg = TransformStamped()
    msg.header.stamp = rospy.Time.now()
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = (
        float(v) for v in pose.translation)
    q = msg.transform.rotation
    q.x, q.y, q.z, q.w = quaternion_from_rotation(pose.rotation)
    return msg


def main() -> None:
    rospy.init_node("mounting_tf")
    config = load_validated_config()
    robot = config.robot(rospy.get_param("~robot"))
    base = robot.frame(BASE_LINK)
    broadcaster = tf2_ros.StaticTransformBroadcaster()
    broadcaster.sendTransform([
        transform(base, robot.frame(CAMERA_FRAME), robot.camera_mount),
        transform(base, robot.frame(TAG_FRAME), robot.tag_mount),
    ])
    rospy.loginfo("published the %s mountings under %s", robot.name, base)
    release_clock()   # static and latched: no time needed any more
    rospy.spin()
