<!-- A robot's bag of the analysis topics (included by auv.launch and asv.launch).
     Sized for what is recorded (docs/robots.md, "What is recorded"): about 35 KB/s and 160
     messages/s per robot, so a 64 MB write buffer survives some 30 minutes of a stalled SD card
     before rosbag drops anything, and 128 KB chunks put at most about 4 s of data at risk if the
     Pi loses power (the open chunk is only in memory). -->
<launch>
  <arg name="namespace" doc="the robot's namespace (the recorder runs in it)"/>
  <arg name="topics" doc="the topics to record, space-separated"/>
  <arg name="bag_prefix" doc="bag name prefix (a timestamp follows)"/>
  <arg name="respawn" default="true"/>
  <arg name="buffer_mb" default="64" doc="rosbag record -b: messages waiting for the disk"/>
  <arg name="chunk_kb" default="128" doc="rosbag record chunk size"/>
  <node pkg="rosbag" type="record" name="record" ns="$(arg namespace)" respawn="$(arg respawn)"
        args="-o $(arg bag_prefix) --lz4 --tcpnodelay -b $(arg buffer_mb) --chunksize=$(arg chunk_kb)
              $(arg topics)"/>
</launch>
