<!-- The tag detector in a nodelet manager (the camera driver can share it), or standalone.
     roslaunch caves_bringup detector.launch image:=camera/image_raw id_whitelist:="[0]" -->
<launch>
  <arg name="manager" default="vision_manager" doc="nodelet manager to load into"/>
  <arg name="start_manager" default="true" doc="start the manager here"/>
  <arg name="standalone" default="false" doc="run as its own node instead of a nodelet"/>
  <arg name="image" default="camera/image_raw" doc="image topic (sensor_msgs/Image)"/>
  <arg name="camera_info" default="camera/camera_info" doc="used with estimate_pose"/>
  <arg name="id_whitelist" default="[]" doc="tag ids to report, e.g. [1]; [] = all"/>
  <arg name="id_whitelist_command" default=""
       doc="instead: a command printing them (the robot launch files: launch_value tag-whitelist)"/>
  <arg name="whitelist_given" default="$(eval id_whitelist_command == '')"/>
  <arg name="config" default="$(dirname)/../config/detector.yaml"/>
  <arg name="threads" default="1"/>
  <arg name="decimate" default="2.0"/>
  <arg name="roi_tracking" default="true"/>
  <arg name="estimate_pose" default="false"/>
  <arg name="vet_config" default="$(dirname)/../config/vet.yaml"
       doc="with estimate_pose: the tags' size is this file's tag_size_m"/>
  <arg name="respawn" default="false" doc="restart if it dies (a loader reloads into a new manager)"/>

  <node if="$(eval start_manager and not standalone)" pkg="nodelet" type="nodelet"
        name="$(arg manager)" args="manager" output="screen" respawn="$(arg respawn)"/>

  <node pkg="nodelet" type="nodelet" name="tag_detector" unless="$(arg standalone)" clear_params="true"
        args="load caves_vision/TagDetector $(arg manager)" output="screen"
        respawn="$(arg respawn)" respawn_delay="2">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(arg whitelist_given)" param="id_whitelist" subst_value="true">$(arg id_whitelist)</rosparam>
    <param unless="$(arg whitelist_given)" name="id_whitelist" type="yaml"
           command="$(arg id_whitelist_command)"/>
    <param name="threads" value="$(arg threads)"/>
    <param name="decimate" value="$(arg decimate)"/>
    <param name="roi_tracking" value="$(arg roi_tracking)"/>
    <param name="estimate_pose" value="$(arg estimate_pose)"/>
    <param if="$(arg estimate_pose)" name="tag_size_m" type="double"
           command="$(find caves_bringup)/launch_value tag-size $(arg vet_config)"/>
    <remap from="image" to="$(arg image)"/>
    <remap from="camera_info" to="$(arg camera_info)"/>
  </node>

  <node pkg="caves_vision" type="tag_detector_node" name="tag_detector" if="$(arg standalone)"
        clear_params="true"
        output="screen" respawn="$(arg respawn)" respawn_delay="2">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(arg whitelist_given)" param="id_whitelist" subst_value="true">$(arg id_whitelist)</rosparam>
    <param unless="$(arg whitelist_given)" name="id_whitelist" type="yaml"
           command="$(arg id_whitelist_command)"/>
    <param name="threads" value="$(arg threads)"/>
    <param name="decimate" value="$(arg decimate)"/>
    <param name="roi_tracking" value="$(arg roi_tracking)"/>
    <param name="estimate_pose" value="$(arg estimate_pose)"/>
    <param if="$(arg estimate_pose)" name="tag_size_m" type="double"
           command="$(find caves_bringup)/launch_value tag-size $(arg vet_config)"/>
    <remap from="image" to="$(arg image)"/>
    <remap from="camera_info" to="$(arg camera_info)"/>
  </node>
</launch>
