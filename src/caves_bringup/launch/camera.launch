<!-- One robot's camera and tag detector in one nodelet manager: frames pass as shared pointers.
     roslaunch caves_bringup camera.launch robot:=auv namespace:=bluerov device:=/dev/video0 -->
<launch>
  <arg name="robot" doc="auv (U, BlueROV2) or asv (S, MallARD)"/>
  <arg name="namespace" doc="the robot's namespace, as vet_config gives it (checked)"/>
  <arg name="device" default="/dev/video0" doc="V4L2 device, index, or a video file (replay, tests)"/>
  <arg name="camera_info_url" default="file://$(dirname)/../config/cameras/$(arg namespace).yaml"/>
  <arg name="rate_hz" default="30.0"/>
  <arg name="loop" default="false" doc="video files: start again at the end"/>
  <arg name="vet_config" default="$(dirname)/../config/vet.yaml"
       doc="the detector reports the other robot's tag, as this file says"/>
  <arg name="detector_config" default="$(dirname)/../config/detector.yaml"/>
  <arg name="respawn" default="false" doc="restart the manager if it dies (true on the robots)"/>

  <include file="$(dirname)/check_config.launch">
    <arg name="robot" value="$(arg robot)"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="config" value="$(arg vet_config)"/>
  </include>
  <group ns="$(arg namespace)">
    <node pkg="nodelet" type="nodelet" name="vision_manager" args="manager" output="screen"
          respawn="$(arg respawn)" respawn_delay="2"/>
    <node pkg="nodelet" type="nodelet" name="camera" clear_params="true"
          args="load caves_vision/CameraDriver vision_manager"
          output="screen" respawn="$(arg respawn)" respawn_delay="2">
      <param name="device" value="$(arg device)"/>
      <param name="rate_hz" value="$(arg rate_hz)"/>
      <param name="loop" value="$(arg loop)"/>
      <param name="frame_id" value="$(arg namespace)/camera_optical_frame"/>
      <param name="camera_name" value="$(arg namespace)_camera"/>
      <param name="camera_info_url" value="$(arg camera_info_url)"/>
      <remap from="image_raw" to="camera/image_raw"/>
      <remap from="camera_info" to="camera/camera_info"/>
    </node>
    <include file="$(dirname)/detector.launch">
      <arg name="start_manager" value="false"/>
      <arg name="image" value="camera/image_raw"/>
      <arg name="id_whitelist_command"
           value="$(find caves_bringup)/launch_value tag-whitelist $(arg vet_config) $(arg robot)"/>
      <arg name="config" value="$(arg detector_config)"/>
      <arg name="vet_config" value="$(arg vet_config)"/>
      <arg name="respawn" value="$(arg respawn)"/>
    </include>
  </group>
</launch>
