<?xml version="1.0"?>
<package format="2">
  <name>caves_common</name>
  <version>0.1.0</version>
  <description>The shared ROS-free core of CAVES: configuration validation, angles, frames and the
    pinhole camera, and the VET configuration (config/vet.yaml) with each robot's identity.
    Pure Python, no ROS needed.</description>
  <maintainer email="caves@example.org">CAVES developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <build_depend>python3-catkin-pkg</build_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
</package>
