"""CAVES control: the Virtual Elastic Tether law and the sub-task controllers.

Every module in this package is pure Python (numpy and PyYAML only) and importable without ROS;
the rospy shells live in ``caves_control.ros``.
"""
