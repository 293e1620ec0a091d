// caves_vision/TagDetector: the detector core as a nodelet (docs/vision.md).
//
// Subscribes  image (sensor_msgs/Image via image_transport: mono8, bgr8, rgb8),
//             camera_info (only with ~estimate_pose)
// Publishes   tag_detections (caves_msgs/TagDetectionArray, the image's header),
//             ~debug_image (bgr8, computed only while subscribed), diagnostics
#include <cmath>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <caves_msgs/TagDetectionArray.h>
#include <cv_bridge/cv_bridge.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/publisher.h>
#include <image_transport/image_transport.h>
#include <nodelet/nodelet.h>
#include <opencv2/imgproc.hpp>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/image_encodings.h>

#include "caves_vision/debug_image.hpp"
#include "caves_vision/tag_detector_core.hpp"

namespace caves_vision {

namespace enc = sensor_msgs::image_encodings;

// Frames waiting for the detector: the newest only. A detector slower than its camera (a frame
// searched whole in murky water takes 15-25 ms here, 2-3 times that on a Pi 4, against 33 ms
// between frames) then drops the stale frames and answers the newest, instead of falling a
// queue behind and acting on the past (apriltag_ros's continuous_detector subscribes with 1
// too). The simulations' lockstep has one frame in flight per camera: nothing is dropped there.
constexpr uint32_t kImageQueue = 1;

class TagDetectorNodelet : public nodelet::Nodelet {
 public:
  ~TagDetectorNodelet() override;

 private:
  void onInit() override;
  void on_image(const sensor_msgs::ImageConstPtr& msg);
  void on_camera_info(const sensor_msgs::CameraInfoConstPtr& msg);
  bool gray_view(const sensor_msgs::Image& msg, GrayView& view);
  void processing_status(diagnostic_updater::DiagnosticStatusWrapper& status);

  std::unique_ptr<TagDetectorCore> core_;
  std::unique_ptr<image_transport::ImageTransport> it_, private_it_;
  image_transport::Subscriber image_sub_;
  image_transport::Publisher debug_pub_;
  ros::Subscriber info_sub_;
  ros::Publisher detections_pub_;
  cv::Mat gray_;  // conversion buffer for colour images, allocated once
  std::mutex mutex_;

  std::unique_ptr<diagnostic_updater::Updater> updater_;
  double min_rate_ = 1.0, max_rate_ = 100.0;
  std::unique_ptr<diagnostic_updater::FrequencyStatus> input_rate_, detection_rate_;
  double time_sum_ms_ = 0.0, time_max_ms_ = 0.0;
  int time_count_ = 0, skipped_ = 0, debug_images_ = 0, too_small_ = 0, pose_refused_ = 0;
  int low_contrast_ = 0, averaged_ = 0, acquired_ = 0, in_turn_ = 0;
  std::pair<int, int> camera_size_{0, 0};
};

namespace {

template <typename T>
T param(ros::NodeHandle& nh, const std::string& name, const T& fallback) {
  T value;
  nh.param<T>(name, value, fallback);
  return value;
}

// Quaternion of a row-major rotation matrix.
geometry_msgs::Quaternion to_quaternion(const std::array<double, 9>& R) {
  geometry_msgs::Quaternion q;
  auto part = [](double v) { return std::sqrt(std::max(0.0, v)) / 2.0; };
  q.w = part(1.0 + R[0] + R[4] + R[8]);
  q.x = std::copysign(part(1.0 + R[0] - R[4] - R[8]), R[7] - R[5]);
  q.y = std::copysign(part(1.0 - R[0] + R[4] - R[8]), R[2] - R[6]);
  q.z = std::copysign(part(1.0 - R[0] - R[4] + R[8]), R[3] - R[1]);
  return q;
}

DetectorParams read_params(ros::NodeHandle& pnh) {
  DetectorParams p;
  p.family = param(pnh, "family", p.family);
  p.id_whitelist = param(pnh, "id_whitelist", p.id_whitelist);
  p.decimate = param(pnh, "decimate", p.decimate);
  p.blur = param(pnh, "blur", p.blur);
  p.min_white_black_diff = param(pnh, "min_white_black_diff", p.min_white_black_diff);
  p.refine_edges = param(pnh, "refine_edges", p.refine_edges);
  p.decode_sharpening = param(pnh, "decode_sharpening", p.decode_sharpening);
  p.min_decision_margin = param(pnh, "min_decision_margin", p.min_decision_margin);
  p.max_hamming = param(pnh, "max_hamming", p.max_hamming);
  p.threads = param(pnh, "threads", p.threads);
  p.roi_tracking = param(pnh, "roi_tracking", p.roi_tracking);
  p.estimate_pose = param(pnh, "estimate_pose", p.estimate_pose);
  p.tag_size_m = param(pnh, "tag_size_m", p.tag_size_m);
  p.low_contrast = param(pnh, "low_contrast", p.low_contrast);
  p.low_contrast_smoothing_px = param(pnh, "low_contrast_smoothing_px",
                                      p.low_contrast_smoothing_px);
  p.low_contrast_scale_px = param(pnh, "low_contrast_scale_px", p.low_contrast_scale_px);
  p.low_contrast_noise_sigmas = param(pnh, "low_contrast_noise_sigmas",
                                      p.low_contrast_noise_sigmas);
  p.low_contrast_frames = param(pnh, "low_contrast_frames", p.low_contrast_frames);
  p.code_tracking = param(pnh, "code_tracking", p.code_tracking);
  p.code_acquisition = param(pnh, "code_acquisition", p.code_acquisition);
  p.low_contrast_spread = param(pnh, "low_contrast_spread", p.low_contrast_spread);
  return p;
}

}  // namespace

void TagDetectorNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  const DetectorParams params = read_params(pnh);
  const std::string error = validate(params);
  if (!error.empty()) {
    NODELET_FATAL("TagDetector: invalid parameter ~%s", error.c_str());
    throw std::invalid_argument("TagDetector: invalid parameter ~" + error);
  }
  core_ = std::make_unique<TagDetectorCore>(params);

  detections_pub_ = nh.advertise<caves_msgs::TagDetectionArray>("tag_detections", 10);
  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  private_it_ = std::make_unique<image_transport::ImageTransport>(pnh);
  debug_pub_ = private_it_->advertise("debug_image", 1);

  updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  updater_->setHardwareID("caves_vision");
  min_rate_ = param(pnh, "diagnostics_min_rate_hz", 20.0);
  max_rate_ = param(pnh, "diagnostics_max_rate_hz", 60.0);
  input_rate_ = std::make_unique<diagnostic_updater::FrequencyStatus>(
      diagnostic_updater::FrequencyStatusParam(&min_rate_, &max_rate_, 0.1, 10), "input rate");
  detection_rate_ = std::make_unique<diagnostic_updater::FrequencyStatus>(
      diagnostic_updater::FrequencyStatusParam(&min_rate_, &max_rate_, 1.0, 10), "detection rate");
  updater_->add(*input_rate_);
  updater_->add(*detection_rate_);
  updater_->add("processing time", this, &TagDetectorNodelet::processing_status);
  // Subscribed last: the manager's worker threads call on_image as soon as a frame comes (at
  // once, from a camera publishing in this manager), possibly before onInit has returned, and
  // on_image uses all of the above (test/test_nodelet_load.cpp).
  image_sub_ = it_->subscribe("image", kImageQueue, &TagDetectorNodelet::on_image, this);
  if (params.estimate_pose) {
    info_sub_ = nh.subscribe("camera_info", 1, &TagDetectorNodelet::on_camera_info, this);
  }
  NODELET_INFO("TagDetector: family %s, decimate %.1f, %d thread(s), ROI tracking %s",
               params.family.c_str(), params.decimate, params.threads,
               params.roi_tracking ? "on" : "off");
}

// Torn down in this order: no frame or camera_info after the first two lines; tag_detections
// goes last, so its subscribers see the detector go only when its image transports (plugin
// libraries loaded through class_loader) and its core are gone (test/test_nodelet_load.cpp).
TagDetectorNodelet::~TagDetectorNodelet() {
  image_sub_.shutdown();
  info_sub_.shutdown();
  debug_pub_.shutdown();
  private_it_.reset();
  it_.reset();
  updater_.reset();
  core_.reset();
  detections_pub_.shutdown();
}

void TagDetectorNodelet::on_camera_info(const sensor_msgs::CameraInfoConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto& K = msg->K;
  const auto& roi = msg->roi;
  // the core ignores an uncalibrated (K zero), non-finite or sizeless one: no pose from it
  const caves_vision::Camera camera = caves_vision::camera_from_info(
      {K[0], K[1], K[2], K[3], K[4], K[5], K[6], K[7], K[8]}, static_cast<int>(msg->width),
      static_cast<int>(msg->height), static_cast<int>(msg->binning_x),
      static_cast<int>(msg->binning_y), static_cast<int>(roi.x_offset),
      static_cast<int>(roi.y_offset), static_cast<int>(roi.width), static_cast<int>(roi.height));
  core_->set_camera(camera);
  camera_size_ = {camera.width, camera.height};
}

bool TagDetectorNodelet::gray_view(const sensor_msgs::Image& msg, GrayView& view) {
  const int w = static_cast<int>(msg.width), h = static_cast<int>(msg.height);
  if (w <= 0 || h <= 0 || msg.width > 1u << 15 || msg.height > 1u << 15) {
    NODELET_WARN_THROTTLE(5.0, "TagDetector: %ux%u image skipped", msg.width, msg.height);
    return false;
  }
  if (msg.encoding == enc::MONO8) {
    if (msg.step < msg.width || msg.data.size() < static_cast<size_t>(msg.step) * msg.height) {
      NODELET_WARN_THROTTLE(5.0, "TagDetector: mono8 image with inconsistent step/size skipped");
      return false;
    }
    view = {msg.data.data(), w, h, static_cast<int>(msg.step)};  // shared, not copied
    return true;
  }
  int code = -1;
  if (msg.encoding == enc::BGR8) code = cv::COLOR_BGR2GRAY;
  if (msg.encoding == enc::RGB8) code = cv::COLOR_RGB2GRAY;
  if (code < 0) {
    NODELET_WARN_THROTTLE(5.0, "TagDetector: unsupported encoding '%s' (mono8, bgr8, rgb8): frame "
                          "skipped", msg.encoding.c_str());
    return false;
  }
  if (msg.step < 3 * msg.width || msg.data.size() < static_cast<size_t>(msg.step) * msg.height) {
    NODELET_WARN_THROTTLE(5.0, "TagDetector: colour image with inconsistent step/size skipped");
    return false;
  }
  const cv::Mat colour(h, w, CV_8UC3, const_cast<uint8_t*>(msg.data.data()), msg.step);
  try {
    cv::cvtColor(colour, gray_, code);  // reuses gray_'s buffer once it has the right size
  } catch (const cv::Exception& error) {
    NODELET_WARN_THROTTLE(5.0, "TagDetector: colour conversion failed, frame skipped: %s",
                          error.what());
    return false;
  }
  view = {gray_.data, gray_.cols, gray_.rows, static_cast<int>(gray_.step)};
  return true;
}

void TagDetectorNodelet::on_image(const sensor_msgs::ImageConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  input_rate_->tick();
  GrayView view;
  if (!gray_view(*msg, view)) {
    ++skipped_;
    updater_->update();
    return;
  }
  const ros::WallTime start = ros::WallTime::now();
  const std::vector<Detection>& detections = core_->detect(view);
  if (core_->stats().too_small) {
    ++too_small_;
    NODELET_WARN_THROTTLE(5.0, "TagDetector: a %dx%d image is too small to hold a tag (at least "
                          "%d px a side, %.0f after decimation): not searched", view.width,
                          view.height, caves_vision::kMinImageSidePx,
                          caves_vision::kMinDecimatedSidePx);
  }
  low_contrast_ += core_->stats().low_contrast_searches > 0;
  averaged_ += core_->stats().averaged_frames > 0;
  acquired_ += core_->stats().code_acquired > 0;
  in_turn_ += core_->stats().in_turn;
  if (core_->stats().pose_refused) {
    ++pose_refused_;
    NODELET_WARN_THROTTLE(5.0, "TagDetector: camera_info is for %dx%d images but this one is "
                          "%dx%d: no pose (calibrate the camera at this size, or publish its "
                          "camera_info)", camera_size_.first, camera_size_.second, view.width,
                          view.height);
  }
  caves_msgs::TagDetectionArrayPtr out(new caves_msgs::TagDetectionArray);
  out->header = msg->header;
  out->image_width = msg->width;
  out->image_height = msg->height;
  out->detections.resize(detections.size());
  for (size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    caves_msgs::TagDetection& m = out->detections[i];
    m.id = d.id;
    for (int k = 0; k < 4; ++k) {
      m.corners[k].x = d.corners[k].x;
      m.corners[k].y = d.corners[k].y;
    }
    m.centre.x = d.centre.x;
    m.centre.y = d.centre.y;
    m.side_px = d.side_px;
    m.diagonal_px = d.diagonal_px;
    m.yaw_rad = d.yaw_rad;
    m.decision_margin = d.decision_margin;
    m.hamming = d.hamming;
    m.has_pose = d.has_pose;
    if (d.has_pose) {
      m.pose.position.x = d.translation[0];
      m.pose.position.y = d.translation[1];
      m.pose.position.z = d.translation[2];
      m.pose.orientation = to_quaternion(d.rotation);
    }
  }
  const double ms = (ros::WallTime::now() - start).toSec() * 1e3;
  time_sum_ms_ += ms;
  time_max_ms_ = std::max(time_max_ms_, ms);
  ++time_count_;
  if (!detections.empty()) detection_rate_->tick();
  detections_pub_.publish(out);
  if (debug_pub_.getNumSubscribers() > 0) {
    cv_bridge::CvImage debug(msg->header, enc::BGR8);
    draw_debug_image(cv::Mat(view.height, view.width, CV_8UC1, const_cast<uint8_t*>(view.data),
                             view.stride),
                     detections, debug.image);
    debug_pub_.publish(debug.toImageMsg());
    ++debug_images_;
  }
  updater_->update();
}

void TagDetectorNodelet::processing_status(diagnostic_updater::DiagnosticStatusWrapper& status) {
  const double mean = time_count_ ? time_sum_ms_ / time_count_ : 0.0;
  status.summary(diagnostic_msgs::DiagnosticStatus::OK, "processing time per frame");
  status.add("frames", time_count_);
  status.add("mean ms", mean);
  status.add("max ms", time_max_ms_);
  status.add("skipped frames (bad encoding or size)", skipped_);
  status.add("debug images", debug_images_);
  status.add("frames too small for a tag", too_small_);
  status.add("frames without pose (camera_info of another size)", pose_refused_);
  status.add("frames through the low-contrast stage", low_contrast_);
  status.add("frames searched in the mean of frames", averaged_);
  status.add("frames with a tag acquired by its code", acquired_);
  status.add("frames lost, the full-frame searches in turn", in_turn_);
  time_sum_ms_ = time_max_ms_ = 0.0;
  time_count_ = skipped_ = debug_images_ = too_small_ = pose_refused_ = 0;
  low_contrast_ = averaged_ = acquired_ = in_turn_ = 0;
}

}  // namespace caves_vision

PLUGINLIB_EXPORT_CLASS(caves_vision::TagDetectorNodelet, nodelet::Nodelet)
