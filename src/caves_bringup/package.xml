<?xml version="1.0"?>
<package format="2">
  <name>caves_bringup</name>
  <version>0.1.0</version>
  <description>The robots' and the simulation's launch files, the configuration they read
    (config/: vet, detector, bridge, mission, sim, scenarios, camera calibrations) and
    launch_value, which hands launch files values from the validated configuration.
    U: roslaunch caves_bringup auv.launch; S: roslaunch caves_bringup asv.launch.</description>
  <maintainer email="caves@example.org">CAVES developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <exec_depend>caves_bridge</exec_depend>
  <exec_depend>caves_common</exec_depend>
  <exec_depend>caves_control</exec_depend>
  <exec_depend>caves_sim</exec_depend>
  <exec_depend>caves_vision</exec_depend>
  <exec_depend>nodelet</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
</package>
