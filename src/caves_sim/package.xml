<?xml version="1.0"?>
<package format="2">
  <name>caves_sim</name>
  <version>0.1.0</version>
  <description>The CAVES stub simulator: BlueROV2 Heavy (6 DoF) and MallARD (3 DoF) in Fossen's
    form in the paper's tank, synthetic cameras (geometric and rendered), disturbances, and the
    lockstep physics node that owns /clock.</description>
  <maintainer email="caves@example.org">CAVES developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <build_depend>python3-catkin-pkg</build_depend>
  <depend>libopencv-dev</depend>

  <exec_depend>caves_bridge</exec_depend>
  <exec_depend>caves_common</exec_depend>
  <exec_depend>caves_control</exec_depend>
  <exec_depend>caves_msgs</exec_depend>
  <exec_depend>caves_vision</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rviz</exec_depend>
</package>
