"""Thin rospy shells around the pure classes of caves_control."""
