<!-- One robot's VET controller and its camera/tag mountings, in the robot's namespace.
     roslaunch launch/controller.launch robot:=auv parameter_set:=tank -->
<launch>
  <arg name="robot" doc="auv (U, BlueROV2) or asv (S, MallARD)"/>
  <arg name="parameter_set" default="sim" doc="sim | tank: the paper's two gain sets"/>
  <arg name="config" default="$(dirname)/../config/vet.yaml" doc="VET configuration file"/>
  <arg name="namespace" default="$(eval {'auv': 'bluerov', 'asv': 'mallard'}.get(robot, robot))"
       doc="must match the robot's namespace in the configuration"/>

  <group ns="$(arg namespace)">
    <node pkg="caves_control" type="mounting_tf" name="mounting_tf" required="true">
      <param name="robot" value="$(arg robot)"/>
      <param name="parameter_set" value="$(arg parameter_set)"/>
      <rosparam command="load" file="$(arg config)" ns="vet"/>
    </node>
    <node pkg="caves_control" type="vet_controller" name="vet_controller" required="true"
          output="screen">
      <param name="robot" value="$(arg robot)"/>
      <param name="parameter_set" value="$(arg parameter_set)"/>
      <rosparam command="load" file="$(arg config)" ns="vet"/>
    </node>
  </group>
</launch>
