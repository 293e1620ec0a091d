"""CAVES bridge: each robot's link to its PX4 flight controller over MAVLink (pymavlink).

The pure parts (frame conversion, command gate, depth from pressure, link monitor, PX4's
offboard rules) import without ROS; the rospy shell is ``caves_bridge.ros``. NED and FRD exist
only in this package (docs/frames.md).
"""
