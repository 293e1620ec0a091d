# Depth of the robot: world z of the body origin in metres, z up with the water surface at 0,
# so a robot 1 m under water has z = -1 (docs/frames.md). From the pressure sensor.
std_msgs/Header header
float64 z
