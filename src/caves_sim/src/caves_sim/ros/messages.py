"""The physics node's messages, built from the world's values (frames and signs: docs/frames.md;
REP 103 body axes, the map frame z up)."""
from typing import Sequence, Tuple

import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image, Imu

from caves_common.config import MAP_FRAME
from caves_common.frames import PinholeCamera, quaternion_from_rotation, rotation_from_rpy
from caves_msgs.msg import Depth, ImagePoint, TagDetection, TagDetectionArray


def _orientation(msg, roll: float, pitch: float, yaw: float) -> None:
    msg.x, msg.y, msg.z, msg.w = quaternion_from_rotation(rotation_from_rpy(roll, pitch, yaw))


def planar_pose(stamp: rospy.Time, x: float, y: float, yaw: float) -> PoseStamped:
    """S's SLAM pose in the map frame."""
    pose = PoseStamped()
    pose.header.stamp, pose.header.frame_id = stamp, MAP_FRAME
    pose.pose.position.x, pose.pose.position.y = x, y
    _orientation(pose.pose.orientation, 0.0, 0.0, yaw)
    return pose


def depth(stamp: rospy.Time, frame_id: str, z: float) -> Depth:
    msg = Depth()
    msg.header.stamp, msg.header.frame_id, msg.z = stamp, frame_id, z
    return msg


def imu(stamp: rospy.Time, frame_id: str, attitude: Sequence[float]) -> Imu:
    """The attitude (roll, pitch, yaw) only, as U's controller reads it."""
    msg = Imu()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    _orientation(msg.orientation, *attitude)
    return msg


def odometry(stamp: rospy.Time, child_frame_id: str, eta: Sequence[float],
             nu: Sequence[float]) -> Odometry:
    """Ground truth: the pose eta in the map frame, the body velocity nu."""
    odom = Odometry()
    odom.header.stamp, odom.header.frame_id = stamp, MAP_FRAME
    odom.child_frame_id = child_frame_id
    p = odom.pose.pose.position
    p.x, p.y, p.z = eta[:3]
    _orientation(odom.pose.pose.orientation, *eta[3:])
    t = odom.twist.twist
    t.linear.x, t.linear.y, t.linear.z = nu[:3]
    t.angular.x, t.angular.y, t.angular.z = nu[3:]
    return odom


def force(stamp: rospy.Time, value: Sequence[float]) -> WrenchStamped:
    """The scenario's disturbance, in the map frame."""
    msg = WrenchStamped()
    msg.header.stamp, msg.header.frame_id = stamp, MAP_FRAME
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = value
    return msg


def detections(stamp: rospy.Time, frame_id: str, width: int, height: int,
               seen: Sequence[Tuple[int, Sequence[Tuple[float, float]]]]) -> TagDetectionArray:
    """A camera's detections in an image of width x height: (tag id, corners a, b, c, d) each."""
    msg = TagDetectionArray()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.image_width, msg.image_height = width, height
    for tag_id, corners in seen:
        d = TagDetection()
        d.id = tag_id
        d.corners = [ImagePoint(x, y) for x, y in corners]
        msg.detections.append(d)
    return msg


def image(stamp: rospy.Time, frame_id: str, pixels: np.ndarray) -> Image:
    """A rendered mono8 frame."""
    msg = Image()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.height, msg.width = pixels.shape
    msg.encoding, msg.step = "mono8", pixels.shape[1]
    msg.data = pixels.tobytes()
    return msg


def camera_info(stamp: rospy.Time, frame_id: str, c: PinholeCamera) -> CameraInfo:
    """The rendering camera's intrinsics, without distortion."""
    info = CameraInfo()
    info.header.stamp, info.header.frame_id = stamp, frame_id
    info.width, info.height, info.distortion_model = c.width, c.height, "plumb_bob"
    info.D = [0.0] * 5
    info.K = [c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0]
    info.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    info.P = [c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return info
