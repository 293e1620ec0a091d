// rostest (tests/caves_tests/detector_nodelet_load.test): caves_vision/TagDetector loaded, again and
// again, into this process's nodelet loader while frames already flow on its image topic, as
// camera.launch loads it beside a CameraDriver that is publishing. A frame may then reach the
// nodelet's callback (on a worker thread of the loader) while onInit is still running: the
// callback must find everything it uses already made. Frames pass intra-process, so each load
// gets one on its first subscription at once, whatever the machine's load.
#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include <caves_msgs/TagDetectionArray.h>
#include <gtest/gtest.h>
#include <nodelet/loader.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

namespace {

constexpr int kLoads = 20;

sensor_msgs::ImagePtr flat_frame() {
  sensor_msgs::ImagePtr image(new sensor_msgs::Image);
  image->header.frame_id = "camera_optical_frame";
  image->width = 640;
  image->height = 480;
  image->encoding = sensor_msgs::image_encodings::MONO8;
  image->step = image->width;
  image->data.assign(static_cast<size_t>(image->step) * image->height, 120);
  return image;
}

}  // namespace

TEST(DetectorNodeletLoad, FramesArrivingDuringOnInitAreAnsweredNotACrash) {
  ros::NodeHandle nh;
  ros::Publisher frames = nh.advertise<sensor_msgs::Image>("frames", 1);
  std::atomic<double> answered{0.0};  // the stamp of the newest frame answered
  ros::Subscriber answers = nh.subscribe<caves_msgs::TagDetectionArray>(
      "tag_detections", 100, [&answered](const caves_msgs::TagDetectionArrayConstPtr& m) {
        answered = m->header.stamp.toSec();
      });
  ros::AsyncSpinner spinner(1);
  spinner.start();

  std::atomic<bool> running{true};
  const sensor_msgs::ImagePtr image = flat_frame();
  std::thread publisher([&] {  // a frame every 0.2 ms: several during any onInit
    while (running) {
      image->header.stamp = ros::Time::now();
      frames.publish(image);
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });

  nodelet::Loader loader(false);
  const nodelet::M_string remappings{{ros::names::resolve("image"), ros::names::resolve("frames")}};
  const nodelet::V_string argv;
  const std::string name = ros::names::resolve("tag_detector");
  for (int k = 0; k < kLoads; ++k) {
    // a frame published after this load began, answered by this load's nodelet (not an array
    // of the last one still in the queue)
    const double loaded = ros::Time::now().toSec();
    ASSERT_TRUE(loader.load(name, "caves_vision/TagDetector", remappings, argv)) << "load " << k;
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(60.0);
    while (answered < loaded && ros::WallTime::now() < deadline) ros::WallDuration(0.001).sleep();
    EXPECT_GE(answered, loaded) << "load " << k << ": no detection array within 60 s";
    ASSERT_TRUE(loader.unload(name)) << "unload " << k;
  }
  running = false;
  publisher.join();
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "detector_nodelet_load");
  return RUN_ALL_TESTS();
}
