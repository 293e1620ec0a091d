# All tags found in one image. header is the image's header (stamp and camera optical frame),
# copied unchanged so that rates are computed from image stamps.
std_msgs/Header header
uint32 image_width
uint32 image_height
TagDetection[] detections
