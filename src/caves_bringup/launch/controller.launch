<!-- One robot's VET controller and its camera/tag mountings, in the robot's namespace.
     roslaunch caves_bringup controller.launch robot:=auv namespace:=bluerov parameter_set:=tank -->
<launch>
  <arg name="robot" doc="auv (U, BlueROV2) or asv (S, MallARD)"/>
  <arg name="namespace" doc="the robot's namespace, as the configuration gives it (checked)"/>
  <arg name="parameter_set" default="sim" doc="sim | tank: the paper's two gain sets"/>
  <arg name="controller" default="vet" doc="vet | baseline (Yao et al. 2023 one-way IBVS)"/>
  <arg name="config" default="$(dirname)/../config/vet.yaml" doc="VET configuration file"/>
  <arg name="await_self_state_s" default="0.0" doc="lockstep simulation only (see the node)"/>
  <arg name="pose_topic" default="pose" doc="S's SLAM pose (geometry_msgs/PoseStamped) topic"/>
  <arg name="parameter_set_command" default=""
       doc="a command printing the parameter set (sim.launch reads it from the scenario)"/>
  <arg name="area_command" default=""
       doc="S: a command printing the planner's area, which the recovery's search keeps to"/>

  <include file="$(dirname)/check_config.launch">
    <arg name="robot" value="$(arg robot)"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="config" value="$(arg config)"/>
  </include>
  <group ns="$(arg namespace)">
    <!-- each robot has its own tf tree, as on its own master: no robot reads the other's -->
    <remap from="/tf" to="tf"/>
    <remap from="/tf_static" to="tf_static"/>
    <remap from="pose" to="$(arg pose_topic)"/>
    <node pkg="caves_control" type="mounting_tf" name="mounting_tf" required="true"
          clear_params="true">
      <param name="robot" value="$(arg robot)"/>
      <param name="parameter_set" value="$(arg parameter_set)"/>
      <rosparam command="load" file="$(arg config)" ns="vet"/>
    </node>
    <node pkg="caves_control" type="vet_controller" name="vet_controller" required="true"
          clear_params="true"
          output="screen">
      <param name="robot" value="$(arg robot)"/>
      <param name="parameter_set" value="$(arg parameter_set)" if="$(eval parameter_set_command == '')"/>
      <param name="parameter_set" command="$(arg parameter_set_command)"
             unless="$(eval parameter_set_command == '')"/>
      <param name="controller" value="$(arg controller)"/>
      <param name="await_self_state_s" value="$(arg await_self_state_s)"/>
      <param name="area" command="$(arg area_command)" unless="$(eval area_command == '')"/>
      <rosparam command="load" file="$(arg config)" ns="vet"/>
    </node>
  </group>
</launch>
