# One AprilTag seen in one image (docs/frames.md, docs/tether_law.md).

int32 id

# The four corners in the paper's order (fig:adaptive_elastic_force): a, b, c, d go clockwise on
# the screen and, for a tag seen upright, a is the upper-left corner, b upper-right, c lower-right,
# d lower-left. Sides are ab, bc, cd, da; diagonals ac, bd.
ImagePoint[4] corners

# Tag centre c_tag: the mean of the four corners (eq:dim_image).
ImagePoint centre

# Mean side l_bar = (ab + bc + cd + da) / 4 and mean diagonal h_bar = (ac + bd) / 2, pixels
# (eq:dim_image).
float64 side_px
float64 diagonal_px

# In-image yaw psi_C, rad in [-pi, pi]: the rotation of the tag about the camera's optical axis
# (right-handed about optical z, so positive turns image x towards image y, i.e. clockwise on the
# screen). Zero when the edge a->b points along image +x.
float64 yaw_rad

# libapriltag's decision margin (higher is better) and the number of corrected bits.
float32 decision_margin
int32 hamming

# The tag's pose in the camera optical frame (libapriltag's estimate_tag_pose, from camera_info and
# the tag size; the tag frame is libapriltag's: x right, y down, z into the tag). Only when the
# detector's ~estimate_pose is on and camera_info has arrived; has_pose says so.
bool has_pose
geometry_msgs/Pose pose
