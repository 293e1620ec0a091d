<!-- U's (BlueROV2's) whole onboard stack, on its Raspberry Pi: camera and detector (one nodelet
     manager), VET controller and mountings, PX4 bridge (depth and IMU come from it), and a bag of
     what the analysis needs. Bring-up and checks: docs/robots.md.
     roslaunch caves_bringup auv.launch fcu_url:=/dev/ttyAMA0:921600 parameter_set:=tank -->
<launch>
  <arg name="namespace" default="bluerov"
       doc="U's namespace: auv.namespace of vet_config (roslaunch refuses any other)"/>
  <arg name="autopilot" default="" doc="px4_velocity | px4_uuv | ardusub; '' = config/bridge.yaml's (docs/robots.md)"/>
  <arg name="fcu_url" default="/dev/ttyAMA0:921600"
       doc="PX4 link: /dev/tty...[:BAUD], udpin:HOST:PORT (e.g. udpin:0.0.0.0:14540), tcp:HOST:PORT"/>
  <arg name="parameter_set" default="tank" doc="sim | tank: the paper's two gain sets"/>
  <arg name="controller" default="vet" doc="vet | baseline"/>
  <arg name="camera_device" default="/dev/video0" doc="upward camera: V4L2 device or a video file"/>
  <arg name="record" default="true" doc="record the analysis topics"/>
  <arg name="bag_prefix" default="$(env HOME)/caves_$(arg namespace)" doc="bag name prefix (a timestamp follows)"/>
  <arg name="respawn" default="true" doc="restart the camera, detector and bridge if they die"/>
  <arg name="vet_config" default="$(dirname)/../config/vet.yaml"/>

  <include file="$(dirname)/camera.launch">
    <arg name="robot" value="auv"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="device" value="$(arg camera_device)"/>
    <arg name="vet_config" value="$(arg vet_config)"/>   <!-- the detector reports S's tag -->
    <arg name="respawn" value="$(arg respawn)"/>
  </include>
  <include file="$(dirname)/controller.launch">
    <arg name="robot" value="auv"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="parameter_set" value="$(arg parameter_set)"/>
    <arg name="controller" value="$(arg controller)"/>
    <arg name="config" value="$(arg vet_config)"/>
  </include>
  <include file="$(dirname)/bridge.launch">
    <arg name="robot" value="auv"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="fcu_url" value="$(arg fcu_url)"/>
    <arg name="autopilot" value="$(arg autopilot)"/>
    <arg name="config" value="$(arg vet_config)"/>
    <arg name="respawn" value="$(arg respawn)"/>
  </include>
  <include if="$(arg record)" file="$(dirname)/record.launch">
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="bag_prefix" value="$(arg bag_prefix)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="topics" value="/$(arg namespace)/tether_state /$(arg namespace)/cmd_vel
         /$(arg namespace)/tag_detections /$(arg namespace)/depth /$(arg namespace)/imu/data /diagnostics"/>
  </include>
</launch>
