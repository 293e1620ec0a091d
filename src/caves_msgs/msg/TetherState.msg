# State of one robot's end of the Virtual Elastic Tether, published with every command.
# header.stamp is the stamp of the image that produced it (or of the watchdog tick when stale).
std_msgs/Header header

# Zones of eq:elastic_image, per image axis and for the tag centre as a point (the worse of the
# two axes, i.e. the paper's 2-D zone).
uint8 SAFE = 0
uint8 ELASTIC = 1
uint8 DANGER = 2
uint8 LOST = 3
uint8 zone_x
uint8 zone_y
uint8 zone

# True while the other robot's tag is seen in this image (line of sight).
bool line_of_sight
# Seconds since the tag was last seen (0 while it is seen).
float64 time_since_seen_s

# Normalised image error e = (c_tag - c_image) / (W/2, V/2) and its rate (1/s), docs/tether_law.md.
float64 error_x
float64 error_y
float64 error_rate_x
float64 error_rate_y
# In-image yaw psi_C of the tag (rad).
float64 yaw_error

# Camera-frame tether command C_u = [u_x, u_y, u_psi] of Algorithm I (m/s, m/s, rad/s) and the
# same command in the body frame, T_CB * C_u (REP 103 body frame, forward-left-up).
geometry_msgs/Vector3 camera_command
geometry_msgs/Twist body_command

# What this robot's controller is doing with the tether: TRACKING (detection in use), HOLDING
# (tag lost, last command held during the grace period), RELEASED (tag lost for longer, or the
# recovery gave up: tether term zero, the robot holds station), STALE (no detection message at
# all for too long: safe command). With recovery on (config recovery.enabled, our addition beyond
# Algorithm I): PREDICTING (driving to where the other robot is predicted to be) and SEARCHING
# (a bounded search pattern around that prediction) come between HOLDING and RELEASED.
uint8 TRACKING = 0
uint8 HOLDING = 1
uint8 RELEASED = 2
uint8 STALE = 3
uint8 PREDICTING = 4
uint8 SEARCHING = 5
uint8 mode

# Inputs rejected since start-up (NaN corners, corners outside the image, unknown tag id,
# degenerate tag, stamps going backwards, missing self-state), and the last reason.
uint32 rejected_inputs
string last_rejection
