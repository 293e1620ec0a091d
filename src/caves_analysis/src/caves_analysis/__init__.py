"""CAVES run analysis: pure Python on rosbags, no ROS install needed."""
