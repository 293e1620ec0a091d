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

// A new flat frame each time: a published message is shared with the nodelet and must not be
// written again. 160x120 keeps a frame every 0.2 ms cheap to make.
sensor_msgs::ImagePtr flat_frame() {
  sensor_msgs::ImagePtr image(new sensor_msgs::Image);
  image->header.frame_id = "camera_optical_frame";
  image->header.stamp = ros::Time::now();
  image->width = 160;
  image->height = 120;
  image->encoding = sensor_msgs::image_encodings::MONO8;
  image->step = image->width;
  image->data.assign(static_cast<size_t>(image->step) * image->height, 120);
  return image;
}

// Publishes a frame every 0.2 ms (several during any onInit) until destroyed, also when an
// assertion leaves the test early.
class FrameStream {
 public:
  explicit FrameStream(ros::Publisher& frames)
      : thread_([this, &frames] {
          while (running_) {
            frames.publish(flat_frame());
            std::this_thread::sleep_for(std::chrono::microseconds(200));
          }
        }) {}
  ~FrameStream() {
    running_ = false;
    thread_.join();
  }

 private:
  std::atomic<bool> running_{true};
  std::thread thread_;
};

// Waits until done() or the wall-clock deadline; returns done().
template <typename Done>
bool await(Done done, double seconds) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(seconds);
  while (!done() && ros::WallTime::now() < deadline) ros::WallDuration(0.001).sleep();
  return done();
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

  FrameStream stream(frames);

  nodelet::Loader loader(false);
  const nodelet::M_string remappings{{ros::names::resolve("image"), ros::names::resolve("frames")}};
  const nodelet::V_string argv;
  const std::string name = ros::names::resolve("tag_detector");
  for (int k = 0; k < kLoads; ++k) {
    // a frame published after this load began, answered by this load's nodelet (not an array
    // of the last one still in the queue)
    const double loaded = ros::Time::now().toSec();
    ASSERT_TRUE(loader.load(name, "caves_vision/TagDetector", remappings, argv)) << "load " << k;
    EXPECT_TRUE(await([&] { return answered >= loaded; }, 60.0))
        << "load " << k << ": no detection array within 60 s";
    ASSERT_TRUE(loader.unload(name)) << "unload " << k;
    // A nodelet unloaded in the middle of a frame is destroyed when that frame's callback
    // returns, on the loader's worker thread. The next load waits for it to be gone (its
    // detections publisher goes last, tag_detector_nodelet.cpp), so the two never overlap.
    ASSERT_TRUE(await([&] { return answers.getNumPublishers() == 0; }, 60.0))
        << "unload " << k << ": the nodelet still publishes 60 s later";
  }
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "detector_nodelet_load");
  return RUN_ALL_TESTS();
}
