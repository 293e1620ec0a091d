<?xml version="1.0"?>
<package format="2">
  <name>caves_experiments</name>
  <version>0.1.0</version>
  <description>CAVES experiments in simulation: a run on its own master (./caves run), campaigns
    in process, through ROS or on a Dask cluster (./caves campaign), and the paper's experiments
    with their claims checked (make demo).</description>
  <maintainer email="caves@example.org">CAVES developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <build_depend>python3-catkin-pkg</build_depend>

  <exec_depend>caves_analysis</exec_depend>
  <exec_depend>caves_common</exec_depend>
  <exec_depend>caves_control</exec_depend>
  <exec_depend>caves_sim</exec_depend>
  <exec_depend>caves_vision</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <!-- dask/distributed (PyPI, no rosdep key): installed into .venv from requirements.txt -->
</package>
