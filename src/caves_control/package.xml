<?xml version="1.0"?>
<package format="2">
  <name>caves_control</name>
  <version>0.1.0</version>
  <description>The Virtual Elastic Tether law (Algorithm I), the sub-task controllers E^U and E^S,
    and the controller nodes of the BlueROV2 (U) and MallARD (S).</description>
  <maintainer email="caves@example.org">CAVES developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <build_depend>python3-catkin-pkg</build_depend>

  <exec_depend>caves_common</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>caves_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>rostest</test_depend>
</package>
