<?xml version="1.0"?>
<package format="2">
  <name>caves_bridge</name>
  <version>0.1.0</version>
  <description>The CAVES link to PX4 on each robot: a pymavlink bridge (cmd_vel to body-frame
    velocity setpoints, arm/disarm/OFFBOARD services, attitude, depth from pressure, link
    diagnostics and failsafes) and a fake PX4 vehicle for tests and the MAVLink simulation.</description>
  <maintainer email="caves@example.org">CAVES developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <build_depend>python3-catkin-pkg</build_depend>

  <exec_depend>caves_common</exec_depend>
  <exec_depend>caves_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pymavlink comes from PyPI into the workspace's venv (requirements.txt): no Debian package -->
</package>
