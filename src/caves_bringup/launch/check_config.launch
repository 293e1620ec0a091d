<!-- The start-up check of a robot's configuration, included by controller.launch, camera.launch and
     bridge.launch: a configuration the nodes would refuse, or a namespace other than the one it
     gives the robot, makes roslaunch exit non-zero naming the key before any node starts (the
     nodes check again themselves). roslaunch cannot read a YAML file into an arg, so the
     namespace is an arg of the launch files and this is where the two are held equal. -->
<launch>
  <arg name="robot" doc="auv (U, BlueROV2) or asv (S, MallARD)"/>
  <arg name="namespace" doc="where the launch puts the robot"/>
  <arg name="config" doc="VET configuration file"/>
  <param name="$(arg namespace)/checked_config"
         command="$(find caves_bringup)/launch_value check-vet $(arg config) $(arg robot) $(arg namespace)"/>
</launch>
