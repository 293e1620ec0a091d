// caves_vision/CameraDriver: the robot's USB camera (V4L2 through OpenCV) as a nodelet, loaded
// in the detector's manager so that each frame reaches the detector as a shared pointer, uncopied
// (docs/robots.md).
//
// Publishes  image_raw (sensor_msgs/Image, ~encoding) + camera_info (from ~camera_info_url)
//            through image_transport's CameraPublisher, diagnostics (frame rate, device)
// Parameters ~device ("/dev/video0", a V4L2 index "0", or a video file for tests and replays),
//            ~width 640, ~height 480, ~rate_hz 30, ~fourcc "MJPG" (V4L2 only; "" = driver's),
//            ~encoding mono8 | bgr8, ~frame_id, ~camera_name, ~camera_info_url (file:///...yaml),
//            ~loop (video files: start again at the end), ~reopen_period_s 1
// Stamps      a V4L2 frame by the driver's capture time (frame_stamp.hpp), else when read.
#include <atomic>
#include <cctype>
#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include <camera_info_manager/camera_info_manager.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/publisher.h>
#include <image_transport/image_transport.h>
#include <nodelet/nodelet.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>

#include "caves_vision/frame_stamp.hpp"

namespace caves_vision {

class CameraDriverNodelet : public nodelet::Nodelet {
 public:
  ~CameraDriverNodelet() override {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

 private:
  void onInit() override;
  bool open();
  void capture_loop();
  // age: how long ago the driver captured the frame (frame_stamp.hpp); none: stamped now
  bool publish(const cv::Mat& frame, std::optional<double> age);
  void device_status(diagnostic_updater::DiagnosticStatusWrapper& status);

  std::string device_, fourcc_, encoding_, frame_id_;
  int width_ = 640, height_ = 480;
  double rate_hz_ = 30.0, reopen_period_s_ = 1.0;
  bool loop_ = false, is_file_ = false;
  cv::VideoCapture capture_;
  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::CameraPublisher publisher_;
  std::unique_ptr<camera_info_manager::CameraInfoManager> info_manager_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  double min_rate_ = 0.0, max_rate_ = 0.0;
  std::unique_ptr<diagnostic_updater::FrequencyStatus> frame_rate_;
  std::atomic<bool> running_{false};
  std::atomic<bool> opened_{false};
  std::atomic<int> frames_{0}, failures_{0}, driver_stamps_{0};
  std::string error_;
  std::thread thread_;
};

namespace {

bool is_index(const std::string& s) {
  return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

}  // namespace

void CameraDriverNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  pnh.param<std::string>("device", device_, "/dev/video0");
  pnh.param("width", width_, 640);
  pnh.param("height", height_, 480);
  pnh.param("rate_hz", rate_hz_, 30.0);
  pnh.param<std::string>("fourcc", fourcc_, "MJPG");
  pnh.param<std::string>("encoding", encoding_, sensor_msgs::image_encodings::MONO8);
  pnh.param<std::string>("frame_id", frame_id_, "camera_optical_frame");
  pnh.param("loop", loop_, false);
  pnh.param("reopen_period_s", reopen_period_s_, 1.0);
  std::string camera_name, info_url;
  pnh.param<std::string>("camera_name", camera_name, "camera");
  pnh.param<std::string>("camera_info_url", info_url, "");

  std::string error;
  if (device_.empty()) error = "device: empty";
  else if (width_ <= 0 || height_ <= 0) error = "width, height: must be > 0";
  else if (!(rate_hz_ > 0.0)) error = "rate_hz: must be > 0";
  else if (encoding_ != "mono8" && encoding_ != "bgr8") error = "encoding: mono8 or bgr8, got " + encoding_;
  else if (!fourcc_.empty() && fourcc_.size() != 4) error = "fourcc: four characters or empty";
  else if (!(reopen_period_s_ > 0.0)) error = "reopen_period_s: must be > 0";
  if (!error.empty()) {
    NODELET_FATAL("CameraDriver: invalid parameter ~%s", error.c_str());
    throw std::invalid_argument("CameraDriver: invalid parameter ~" + error);
  }
  is_file_ = !is_index(device_) && device_.rfind("/dev/", 0) != 0;

  info_manager_ = std::make_unique<camera_info_manager::CameraInfoManager>(nh, camera_name, info_url);
  if (!info_url.empty() && !info_manager_->isCalibrated()) {
    NODELET_FATAL("CameraDriver: ~camera_info_url %s could not be loaded", info_url.c_str());
    throw std::invalid_argument("CameraDriver: ~camera_info_url could not be loaded: " + info_url);
  }
  const sensor_msgs::CameraInfo info = info_manager_->getCameraInfo();
  if (info_manager_->isCalibrated() &&
      (static_cast<int>(info.width) != width_ || static_cast<int>(info.height) != height_)) {
    NODELET_FATAL("CameraDriver: camera_info is for %ux%u but ~width x ~height is %dx%d",
                  info.width, info.height, width_, height_);
    throw std::invalid_argument("CameraDriver: camera_info size differs from ~width, ~height");
  }

  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  publisher_ = it_->advertiseCamera("image_raw", 2);
  updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  updater_->setHardwareID(device_);
  min_rate_ = 0.8 * rate_hz_;
  max_rate_ = 1.2 * rate_hz_;
  frame_rate_ = std::make_unique<diagnostic_updater::FrequencyStatus>(
      diagnostic_updater::FrequencyStatusParam(&min_rate_, &max_rate_, 0.0, 10), "frame rate");
  updater_->add(*frame_rate_);
  updater_->add("device", this, &CameraDriverNodelet::device_status);
  running_ = true;
  thread_ = std::thread(&CameraDriverNodelet::capture_loop, this);
}

bool CameraDriverNodelet::open() {
  capture_.release();
  const bool ok = is_index(device_) ? capture_.open(std::stoi(device_), cv::CAP_V4L2)
                                    : capture_.open(device_, is_file_ ? cv::CAP_ANY : cv::CAP_V4L2);
  if (!ok) {
    error_ = "cannot open " + device_;
    return false;
  }
  if (!is_file_) {
    if (!fourcc_.empty()) {
      capture_.set(cv::CAP_PROP_FOURCC,
                   cv::VideoWriter::fourcc(fourcc_[0], fourcc_[1], fourcc_[2], fourcc_[3]));
    }
    capture_.set(cv::CAP_PROP_FRAME_WIDTH, width_);
    capture_.set(cv::CAP_PROP_FRAME_HEIGHT, height_);
    capture_.set(cv::CAP_PROP_FPS, rate_hz_);
  }
  error_.clear();
  NODELET_INFO("CameraDriver: %s open, %dx%d at %.0f Hz, %s", device_.c_str(), width_, height_,
               rate_hz_, encoding_.c_str());
  return true;
}

void CameraDriverNodelet::capture_loop() {
  // A camera paces itself (read blocks until the next frame); a file is paced at ~rate_hz.
  ros::WallRate file_rate(rate_hz_);
  cv::Mat frame;
  while (running_ && ros::ok()) {
    if (!capture_.isOpened()) {
      opened_ = open();
      if (!opened_) {
        NODELET_ERROR_THROTTLE(10.0, "CameraDriver: %s, retrying every %.1f s", error_.c_str(),
                               reopen_period_s_);
        updater_->force_update();
        ros::WallDuration(reopen_period_s_).sleep();
        continue;
      }
    }
    if (!capture_.read(frame) || frame.empty()) {
      if (is_file_ && !loop_) {
        NODELET_INFO("CameraDriver: end of %s after %d frames", device_.c_str(), frames_.load());
        capture_.release();
        opened_ = false;
        error_ = "end of file";
        break;
      }
      if (!is_file_) {
        ++failures_;
        error_ = "read failed on " + device_;
        NODELET_ERROR_THROTTLE(10.0, "CameraDriver: %s, reopening", error_.c_str());
        ros::WallDuration(reopen_period_s_).sleep();
      }
      capture_.release();   // reopened on the next turn (a file starts again)
      continue;
    }
    // A file's position is not a clock: its frames are stamped when read.
    std::optional<double> age;
    if (!is_file_) {
      const double buffer_ms = capture_.get(cv::CAP_PROP_POS_MSEC);
      const double monotonic_now_s = std::chrono::duration<double>(
          std::chrono::steady_clock::now().time_since_epoch()).count();
      age = frame_age_s(monotonic_now_s, buffer_ms);
      if (!age) {
        NODELET_WARN_THROTTLE(60.0, "CameraDriver: %s gives no usable capture time (buffer "
                              "%.3f ms, monotonic clock %.3f s): frames are stamped when read",
                              device_.c_str(), buffer_ms, monotonic_now_s);
      }
    }
    if (publish(frame, age) && is_file_) file_rate.sleep();
    updater_->update();
  }
}

bool CameraDriverNodelet::publish(const cv::Mat& frame, std::optional<double> age) {
  if (frame.cols != width_ || frame.rows != height_) {
    ++failures_;
    error_ = "frames are " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
             ", not the configured " + std::to_string(width_) + "x" + std::to_string(height_);
    NODELET_ERROR_THROTTLE(10.0, "CameraDriver: %s: not published", error_.c_str());
    return false;
  }
  sensor_msgs::ImagePtr image = boost::make_shared<sensor_msgs::Image>();
  const ros::Time now = ros::Time::now();
  image->header.stamp = age && now.toSec() > *age ? now - ros::Duration(*age) : now;
  if (age) ++driver_stamps_;
  image->header.frame_id = frame_id_;
  image->height = height_;
  image->width = width_;
  image->encoding = encoding_;
  const int channels = encoding_ == "mono8" ? 1 : 3;
  image->step = width_ * channels;
  image->data.resize(static_cast<size_t>(image->step) * height_);
  cv::Mat out(height_, width_, channels == 1 ? CV_8UC1 : CV_8UC3, image->data.data(), image->step);
  if (channels == 1 && frame.channels() == 3) cv::cvtColor(frame, out, cv::COLOR_BGR2GRAY);
  else if (channels == 3 && frame.channels() == 1) cv::cvtColor(frame, out, cv::COLOR_GRAY2BGR);
  else frame.copyTo(out);
  sensor_msgs::CameraInfoPtr info = boost::make_shared<sensor_msgs::CameraInfo>(
      info_manager_->getCameraInfo());
  info->header = image->header;
  publisher_.publish(image, info);   // intra-process subscribers get this very pointer
  ++frames_;
  frame_rate_->tick();
  return true;
}

void CameraDriverNodelet::device_status(diagnostic_updater::DiagnosticStatusWrapper& status) {
  if (opened_ && error_.empty()) status.summary(diagnostic_msgs::DiagnosticStatus::OK, "streaming");
  else status.summary(diagnostic_msgs::DiagnosticStatus::ERROR, error_.empty() ? "closed" : error_);
  status.add("device", device_);
  status.add("frames", frames_.load());
  status.add("failures", failures_.load());
  status.add("stamped at capture (driver's buffer time)", driver_stamps_.load());
  status.add("stamped when read", frames_.load() - driver_stamps_.load());
  status.add("calibrated", info_manager_->isCalibrated());
}

}  // namespace caves_vision

PLUGINLIB_EXPORT_CLASS(caves_vision::CameraDriverNodelet, nodelet::Nodelet)
