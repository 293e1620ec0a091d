// Standalone node for the same class: loads caves_vision/TagDetector into this process.
#include <nodelet/loader.h>
#include <ros/ros.h>

int main(int argc, char** argv) {
  ros::init(argc, argv, "tag_detector");
  nodelet::Loader loader(false);
  const nodelet::M_string remappings(ros::names::getRemappings());
  const nodelet::V_string my_argv;
  if (!loader.load(ros::this_node::getName(), "caves_vision/TagDetector", remappings, my_argv)) {
    ROS_FATAL("tag_detector: could not load caves_vision/TagDetector (see the error above)");
    return 1;
  }
  ros::spin();
  return 0;
}
