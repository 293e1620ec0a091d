<!-- The closed-loop simulation: the physics node (the world, /clock, both cameras) and both
     robots' stacks, each in its namespace and blind to the other's topics.
     roslaunch caves_bringup sim.launch scenario:=$PWD/config/scenarios/exp2_perturbation.yaml controller:=vet
     (add real_time:=true rviz:=true to watch it; camera_mode:=render for the camera images;
     fcu:=mavlink to fly both robots through their PX4 bridges and fake PX4s, in real time)
     `./caves run` starts the same headless on its own master and records the bag. -->
<launch>
  <arg name="scenario" doc="scenario file (config/scenarios/*.yaml), absolute path"/>
  <arg name="controller" default="vet" doc="vet | baseline"/>
  <arg name="camera_mode" default=""
       doc="override the scenario's: geometric | render ('' = the scenario's; the detector
            nodelets are started unless it is geometric)"/>
  <arg name="water" default="" doc="a water preset of sim_config (tank | clear_pond | murky_pond |
       very_murky; '' = the scenario's, else sim_config's default)"/>
  <arg name="bag" default="" doc="record the run to this bag ('' = no bag): the physics node writes
       it itself, so no frame can be dropped (caves_sim.ros.recorder)"/>
  <arg name="real_time" default="false" doc="keep pace with the wall clock"/>
  <arg name="rviz" default="false" doc="show the world, the tether and the cameras (config/caves.rviz)"/>
  <arg name="fcu" default="ros" doc="ros: cmd_vel straight to the physics (lockstep) | mavlink: through
       each robot's bridge and a fake PX4 over loopback UDP (real time)"/>
  <arg name="auv_fcu_port" default="14540" doc="mavlink: U's bridge listens on this UDP port"/>
  <arg name="asv_fcu_port" default="14541" doc="mavlink: S's bridge listens on this UDP port"/>
  <arg name="auv_autopilot" default="px4_velocity" doc="mavlink: U's autopilot profile (px4_velocity | px4_uuv | ardusub)"/>
  <arg name="asv_autopilot" default="px4_velocity" doc="mavlink: S's autopilot profile (px4_velocity | ardurover)"/>
  <arg name="mavlink" default="$(eval fcu == 'mavlink')"/>
  <arg name="vet_config" default="$(dirname)/../config/vet.yaml"/>
  <arg name="sim_config" default="$(dirname)/../config/sim.yaml"/>
  <arg name="detector_config" default="$(dirname)/../config/detector.yaml"/>
  <arg name="value" default="$(find caves_bringup)/launch_value"/>
  <arg name="auv_namespace" default="bluerov" doc="auv.namespace of vet_config (checked)"/>
  <arg name="asv_namespace" default="mallard" doc="asv.namespace of vet_config (checked)"/>

  <param name="/use_sim_time" value="true"/>

  <node pkg="caves_sim" type="physics" name="physics" required="true" output="screen"
        clear_params="true">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="sim_config" value="$(arg sim_config)"/>
    <param name="camera_mode" value="$(arg camera_mode)"/>
    <param name="water" value="$(arg water)"/>
    <param name="real_time" value="$(arg real_time)"/>
    <param name="bag" value="$(arg bag)"/>
    <param name="fcu" value="$(arg fcu)"/>
    <rosparam if="$(arg mavlink)" param="fcu_urls" subst_value="true">
      {auv: "udpout:127.0.0.1:$(arg auv_fcu_port)", asv: "udpout:127.0.0.1:$(arg asv_fcu_port)"}
    </rosparam>
    <rosparam if="$(arg mavlink)" param="autopilots" subst_value="true">
      {auv: "$(arg auv_autopilot)", asv: "$(arg asv_autopilot)"}
    </rosparam>
    <rosparam command="load" file="$(arg vet_config)" ns="vet"/>
  </node>

  <!-- U: BlueROV2 -->
  <include file="$(dirname)/controller.launch">
    <arg name="robot" value="auv"/>
    <arg name="namespace" value="$(arg auv_namespace)"/>
    <arg name="controller" value="$(arg controller)"/>
    <arg name="config" value="$(arg vet_config)"/>
    <arg name="await_self_state_s" value="$(eval 0.0 if mavlink else 5.0)"/>
    <arg name="parameter_set_command" value="$(arg value) scenario $(arg scenario) parameters"/>
  </include>
  <group ns="$(arg auv_namespace)" if="$(eval camera_mode != 'geometric')">
    <include file="$(dirname)/detector.launch">
      <arg name="image" value="camera/image_raw"/>
      <arg name="id_whitelist_command" value="$(arg value) tag-whitelist $(arg vet_config) auv"/>
      <arg name="config" value="$(arg detector_config)"/>
      <arg name="vet_config" value="$(arg vet_config)"/>
    </include>
  </group>

  <!-- S: MallARD -->
  <include file="$(dirname)/controller.launch">
    <arg name="robot" value="asv"/>
    <arg name="namespace" value="$(arg asv_namespace)"/>
    <arg name="controller" value="$(arg controller)"/>
    <arg name="config" value="$(arg vet_config)"/>
    <arg name="await_self_state_s" value="$(eval 0.0 if mavlink else 5.0)"/>
    <arg name="parameter_set_command" value="$(arg value) scenario $(arg scenario) parameters"/>
    <arg name="area_command" value="$(arg value) planner-area $(arg sim_config)"/>
  </include>
  <group ns="$(arg asv_namespace)" if="$(eval camera_mode != 'geometric')">
    <include file="$(dirname)/detector.launch">
      <arg name="image" value="camera/image_raw"/>
      <arg name="id_whitelist_command" value="$(arg value) tag-whitelist $(arg vet_config) asv"/>
      <arg name="config" value="$(arg detector_config)"/>
      <arg name="vet_config" value="$(arg vet_config)"/>
    </include>
  </group>
  <group ns="$(arg asv_namespace)">
    <node pkg="caves_control" type="mission_planner" name="mission_planner" required="true"
          clear_params="true">
      <param name="mission" command="$(arg value) scenario $(arg scenario) mission"/>
      <param name="area" command="$(arg value) planner-area $(arg sim_config)"/>
    </node>
  </group>

  <!-- fcu:=mavlink: each robot's bridge, and the operator's external-control mode + arm -->
  <group if="$(arg mavlink)">
    <include file="$(dirname)/bridge.launch">
      <arg name="robot" value="auv"/>
      <arg name="namespace" value="$(arg auv_namespace)"/>
      <arg name="fcu_url" value="udpin:127.0.0.1:$(arg auv_fcu_port)"/>
      <arg name="autopilot" value="$(arg auv_autopilot)"/>
      <arg name="config" value="$(arg vet_config)"/>
      <!-- U starts under water: the simulated FCUs' surface, caves_bridge.depth.STANDARD_ATMOSPHERE_HPA
           (tests/unit/caves_bridge/test_bridge_logic.py holds the two equal) -->
      <arg name="surface_pressure_hpa" value="1013.25"/>
    </include>
    <include file="$(dirname)/bridge.launch">
      <arg name="robot" value="asv"/>
      <arg name="namespace" value="$(arg asv_namespace)"/>
      <arg name="fcu_url" value="udpin:127.0.0.1:$(arg asv_fcu_port)"/>
      <arg name="autopilot" value="$(arg asv_autopilot)"/>
      <arg name="config" value="$(arg vet_config)"/>
    </include>
    <node ns="$(arg auv_namespace)" pkg="caves_bridge" type="engage" name="engage" output="screen"/>
    <node ns="$(arg asv_namespace)" pkg="caves_bridge" type="engage" name="engage" output="screen"/>
  </group>

  <!-- rviz on Mesa's software renderer now and then crashes while it starts (docs/simulation.md):
       it comes back by itself; the run does not wait for it -->
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(dirname)/../config/caves.rviz"
        respawn="true" respawn_delay="2"/>
</launch>
