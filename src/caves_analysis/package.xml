<?xml version="1.0"?>
<package format="2">
  <name>caves_analysis</name>
  <version>0.1.0</version>
  <description>Analysis of CAVES runs on rosbags (pure Python, no ROS needed): metrics of
    simulated and real runs.</description>
  <maintainer email="caves@example.org">CAVES developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <build_depend>python3-catkin-pkg</build_depend>
  <exec_depend>caves_common</exec_depend>
  <exec_depend>caves_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <!-- rosbags (PyPI, no rosdep key): installed into .venv from requirements.txt -->
</package>
