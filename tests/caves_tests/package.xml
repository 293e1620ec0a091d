<?xml version="1.0"?>
<package format="2">
  <name>caves_tests</name>
  <version>0.1.0</version>
  <description>Workspace-level tests of CAVES: pytest suites for the pure logic (../unit/) and rostest
    launch files with their test nodes (here).</description>
  <maintainer email="caves@example.org">CAVES developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>caves_msgs</exec_depend>
  <exec_depend>caves_bringup</exec_depend>
  <exec_depend>caves_control</exec_depend>
  <exec_depend>caves_sim</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>rostest</test_depend>
</package>
