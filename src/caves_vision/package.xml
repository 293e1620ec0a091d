<?xml version="1.0"?>
<package format="2">
  <name>caves_vision</name>
  <version>0.1.0</version>
  <description>The CAVES tag detector: a C++ core on libapriltag without ROS, the
    caves_vision/TagDetector nodelet and a standalone node for it, the caves_detect tool, and the
    caves_vision/CameraDriver nodelet (V4L2 through OpenCV) for the robots' cameras.</description>
  <maintainer email="caves@example.org">CAVES developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <build_depend>python3-catkin-pkg</build_depend>
  <depend>camera_info_manager</depend>
  <depend>caves_msgs</depend>
  <depend>cv_bridge</depend>
  <depend>diagnostic_updater</depend>
  <depend>geometry_msgs</depend>
  <depend>image_transport</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>libapriltag-dev</depend>
  <depend>libopencv-dev</depend>
  <exec_depend>caves_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
