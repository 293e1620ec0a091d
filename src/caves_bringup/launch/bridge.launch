<!-- One robot's bridge to its autopilot (caves_bridge/fcu_bridge), in the robot's namespace.
     roslaunch caves_bringup bridge.launch robot:=auv namespace:=bluerov fcu_url:=/dev/ttyAMA0:921600 autopilot:=ardusub -->
<launch>
  <arg name="robot" doc="auv (U, BlueROV2) or asv (S, MallARD)"/>
  <arg name="fcu_url" doc="udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT or /dev/tty...[:BAUD]"/>
  <arg name="baud" default="921600" doc="serial baud rate when fcu_url has none"/>
  <arg name="namespace" doc="the robot's namespace, as the configuration gives it (checked)"/>
  <arg name="config" default="$(dirname)/../config/vet.yaml" doc="VET configuration (u_max)"/>
  <arg name="bridge_config" default="$(dirname)/../config/bridge.yaml"/>
  <arg name="autopilot" default="" doc="px4_velocity | px4_uuv | ardusub (U) | ardurover (S); '' = bridge_config's (docs/robots.md)"/>
  <arg name="respawn" default="false" doc="restart the bridge if it dies (true on the robots)"/>
  <arg name="surface_pressure_hpa" default="" doc="'' = the configuration's (0: calibrate at start)"/>

  <include file="$(dirname)/check_config.launch">
    <arg name="robot" value="$(arg robot)"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="config" value="$(arg config)"/>
  </include>
  <group ns="$(arg namespace)">
    <node pkg="caves_bridge" type="fcu_bridge" name="fcu_bridge" output="screen" clear_params="true"
          respawn="$(arg respawn)" respawn_delay="2">
      <param name="robot" value="$(arg robot)"/>
      <param name="fcu_url" value="$(arg fcu_url)"/>
      <param name="baud" value="$(arg baud)"/>
      <param name="autopilot" value="$(arg autopilot)"/>
      <rosparam command="load" file="$(arg config)" ns="vet"/>
      <rosparam command="load" file="$(arg bridge_config)" ns="bridge"/>
      <param if="$(eval surface_pressure_hpa != '')" name="bridge/surface_pressure_hpa" type="double"
             value="$(arg surface_pressure_hpa)"/>
    </node>
  </group>
</launch>
