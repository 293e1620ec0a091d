// The CAVES tag detector core: libapriltag on a mono8 image, without ROS.
//
// Corners are reported in the paper's order a, b, c, d (a upper-left, b upper-right, c lower-right,
// d lower-left of an upright tag; docs/frames.md) in pixel-centre coordinates (the centre of the
// top-left pixel is (0, 0)); centre, mean side and mean diagonal are those of eq:dim_image.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "caves_vision/code_check.hpp"
#include "caves_vision/contrast.hpp"

namespace caves_vision {

struct Point {
  double x = 0.0;
  double y = 0.0;
};

// A borrowed view of an 8-bit grey image: the detector never copies it.
struct GrayView {
  const uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int stride = 0;  // bytes from one row to the next
};

struct DetectorParams {
  std::string family = "tag36h11";
  std::vector<int> id_whitelist;      // empty: every id of the family
  double decimate = 2.0;              // full-frame quad_decimate (>= 1)
  double blur = 0.0;                  // quad_sigma: Gaussian blur (px) before quad detection, >= 0
  int min_white_black_diff = 5;       // qtp: tiles with less grey-level contrast are skipped, 0..255
  bool refine_edges = true;
  double decode_sharpening = 0.25;    // >= 0
  double min_decision_margin = 15.0;  // detections below are dropped
  int max_hamming = 1;                // bits corrected, 0..3
  int threads = 1;                    // libapriltag worker threads and OpenCV's, >= 1
  bool roi_tracking = true;           // search around the last detections first
  double roi_scale = 2.5;             // window side = roi_scale x tag diagonal (+ motion)
  int roi_min_px = 48;                // smallest window side
  double roi_target_side_px = 24.0;   // ROI decimation keeps the tag at least this many px wide
  bool estimate_pose = false;         // needs set_camera()
  double tag_size_m = 0.0;            // edge of the black square, for the pose (config/vet.yaml's,
                                      // set by the launch; 0: none given)
  // The low-contrast stage (contrast.hpp): a tracked window in which the plain search found
  // nothing, and a full frame unless it found every tag of a non-empty whitelist (each id, and
  // each tracked tag where it was: every_wanted_tag_found), are searched again smoothed and
  // normalised to their local contrast.
  bool low_contrast = true;
  double low_contrast_smoothing_px = 1.5;  // full frames; windows a quarter of a bit cell
  double low_contrast_scale_px = 24.0;     // full frames: radius of the local black and white
  double low_contrast_noise_sigmas = 4.0;  // contrast floor in smoothed-noise sigmas
  int low_contrast_frames = 8;  // the mean of the last this many frames (docs/vision.md)
  // A tracked tag no window pass found is looked for at its predicted place by its own code
  // (code_check.hpp).
  bool code_tracking = true;
  // A full frame in which the low-contrast stage left a whitelisted tag missing: each missing id is
  // looked for by its code on the dark squares (dark_squares.hpp) of the frame, then of the mean
  // of frames, no bit wrong.
  bool code_acquisition = true;
  // Missing from low_contrast_frames frames in a row searched whole with all of the low-contrast
  // stage's full-frame searches (the frame, the mean, acquisition in each), the tags are looked
  // for by one of them a frame, in turn (search_whole).
  bool low_contrast_spread = true;
};

// Returns an empty string if the parameters are valid, else what is wrong, naming the parameter.
std::string validate(const DetectorParams& params);

// Sets the parameter `key` (the names of config/detector.yaml) from its text: "2.0", "true",
// "0,1,5" for id_whitelist ("" for none). Returns an empty string, or what is wrong. The one
// home of the names for the tools and the C API (the nodelet reads the same names as ROS
// parameters); values are validated by validate().
std::string set_param(DetectorParams& params, const std::string& key, const std::string& value);

// Pinhole intrinsics, valid for images of width x height only (sensor_msgs/CameraInfo): a pose
// from intrinsics of another size scales the distance by the size ratio.
struct Camera {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  int width = 0, height = 0;
};

// The camera of the images a sensor_msgs/CameraInfo describes: K is for the full-resolution
// width x height; with binning (0 or 1: none) and a region of interest (width 0: the full
// image) the images are roi / binning pixels, and the intrinsics shift and scale with them
// (sensor_msgs/CameraInfo.msg), with pixel centres at integer coordinates.
Camera camera_from_info(const std::array<double, 9>& K, int width, int height, int binning_x,
                        int binning_y, int roi_x, int roi_y, int roi_width, int roi_height);

struct Detection {
  int id = -1;
  std::array<Point, 4> corners;  // a, b, c, d
  Point centre;                  // mean of the corners
  double side_px = 0.0;          // l_bar = (ab + bc + cd + da) / 4
  double diagonal_px = 0.0;      // h_bar = (ac + bd) / 2
  double yaw_rad = 0.0;          // psi_C: rotation about the optical axis, 0 when a->b is along +x
  float decision_margin = 0.0f;
  int hamming = 0;
  bool has_pose = false;
  std::array<double, 9> rotation{};     // camera <- tag, row-major (libapriltag's tag frame)
  std::array<double, 3> translation{};  // tag centre in the camera optical frame, m
};

// eq:dim_image and psi_C from corners a, b, c, d.
void fill_geometry(Detection& detection);

struct FrameStats {
  int roi_searches = 0;      // windows searched this frame
  bool full_frame = false;   // whether the full frame was searched
  double roi_area_px = 0.0;  // pixels covered by the windows
  bool too_small = false;    // the image cannot hold a tag: not searched (no libapriltag call)
  bool pose_refused = false; // estimate_pose, but the camera is for another image size: no pose
  int low_contrast_searches = 0;  // regions searched again, normalised (the low-contrast stage)
  int averaged_frames = 0;        // frames in the mean searched (0: none)
  int code_matches = 0;           // tracked tags found by their code (code_check.hpp)
  int edge_tracks = 0;            // tracked tags followed by their edges, the code read there
  int code_acquired = 0;          // tags found by their code on a dark square (dark_squares.hpp)
  int whole_stages = 0;           // the low-contrast stage's full-frame searches run (of 4)
  bool in_turn = false;           // lost: those searches one a frame, in turn (search_whole)
};

// The smallest image side that can hold a tag36h11 with its white margin (10 cells of at least
// a pixel, and some context): smaller images are not searched.
constexpr int kMinImageSidePx = 16;
// libapriltag's quad threshold works on 4x4-pixel tiles of the decimated image and crashes on
// inputs of less than two tiles: no search runs on a smaller (decimated) window.
constexpr double kMinDecimatedSidePx = 8.0;

class TagDetectorCore {
 public:
  // Throws std::invalid_argument with validate()'s message.
  explicit TagDetectorCore(const DetectorParams& params);
  ~TagDetectorCore();
  TagDetectorCore(const TagDetectorCore&) = delete;
  TagDetectorCore& operator=(const TagDetectorCore&) = delete;

  // Ignored (no pose) unless fx, fy > 0, cx, cy finite and width, height > 0.
  void set_camera(const Camera& camera);
  // Detections in this frame; the reference stays valid until the next call.
  // wanted_out_of_view: the caller knows that no pixel of a wanted tag's black square (the
  // whitelist's ids; without one, any tag's) lies in this image, as a simulator does from its
  // ground truth. The low-contrast stage's full-frame searches of the frame are then not run,
  // nor those of the mean while every frame in it was so told; the frame moves the state on as
  // their finding nothing would (the mean, the frames lost, the turns): the same detections,
  // but for a false positive of theirs (docs/vision.md, "The simulator's frames without the
  // tag").
  const std::vector<Detection>& detect(const GrayView& image, bool wanted_out_of_view = false);
  const FrameStats& stats() const { return stats_; }
  const DetectorParams& params() const { return params_; }
  // Forget the tracked tags and the mean of searched frames (the next frame is searched whole).
  void reset_tracking() {
    tracks_.clear();
    average_frames_ = 0;
    lost_frames_ = 0;
  }

 private:
  struct Impl;
  // Searches w x h pixels at data (stride bytes per row) and adds what it accepts, shifted by
  // (x0, y0) into the frame; returns how many it added. `linear`: the region before the
  // low-contrast stage's curve (CV_32F, w x h), on which a found tag's edges are fitted again
  // (edge_fit.hpp); none for the plain search, whose image is linear.
  int search(const uint8_t* data, int w, int h, int stride, int x0, int y0, double decimate,
             const cv::Mat* linear = nullptr);
  // A full frame plainly searched without every wanted tag: the low-contrast stage's searches
  // of it (all, or one in turn while lost; detect()'s wanted_out_of_view leaves some out).
  void search_whole(const GrayView& image);
  static constexpr int kWholeStages = 4;
  int lost_frames_ = 0;  // frames in a row searched whole that lacked a wanted tag
  // The region again through the low-contrast stage.
  int search_normalised(const GrayView& image, int x0, int y0, int w, int h, double decimate,
                        const ContrastStage& stage);
  bool accepted(int id, float margin, int hamming) const;
  bool duplicate(const Detection& candidate) const;
  // Each id of a non-empty whitelist is in detections_, and each tag tracked into a window
  // found again in it (missing(id): not so for id).
  bool every_wanted_tag_found() const;
  bool missing(int id) const;

  DetectorParams params_;
  std::unique_ptr<Impl> impl_;
  std::vector<Detection> detections_;
  std::vector<Detection> tracks_;
  std::vector<Point> motion_;
  // How a detection was found: plainly, by the low-contrast stage, by it for a backlit tag, by
  // its code at the predicted place, or by the low-contrast stage in the mean of frames.
  enum class Pass { kPlain = 0, kContrast = 1, kBacklit = 2, kCode = 3, kMean = 4 };
  static constexpr int kPasses = 5;
  struct Window {
    int id, track, x0, y0, x1, y1;
    int nx0, ny0, nx1, ny1;    // the smaller window of the low-contrast passes
    double decimate, side_px;  // side_px: the tracked tag's
    Pass pass;                 // how it was found last frame
    int chain;                 // frames in a row it was followed by its edges under 10 sigmas
  };
  ContrastStage window_stage(const Window& window) const;
  bool found_in(const Window& window) const;  // a detection of its id lies inside it
  int search_window(const GrayView& image, const Window& window);
  // The window's tag by its code at the predicted corners; whether it was found.
  bool match_code(const GrayView& image, const Window& window);
  // The window's tag by its edges fitted from the predicted corners, its code read at exactly
  // the fitted ones; whether it was found.
  bool track_by_edges(const GrayView& image, const Window& window);
  std::array<double, 8> predicted(const Window& window) const;  // last corners + last motion
  // The window's low-contrast region (nx0..nx1) smoothed as its stage smooths it (CV_32F).
  const cv::Mat& smoothed_window(const GrayView& image, const Window& window);
  const CodeCheck& code_check(int id);
  // Each whitelisted id not yet found, looked for by its code on the dark squares of `image`
  // (the frame, or the mean of frames), reported as found by `pass`.
  void acquire_by_code(const GrayView& image, Pass pass);
  std::vector<std::pair<int, CodeCheck>> code_checks_;  // by id, made on first use
  Pass pass_ = Pass::kPlain;             // of the search under way
  // How each of detections_ and tracks_ was found: its pass, and Window::chain (0: not followed
  // by its edges, or at 10 sigmas).
  struct Found {
    Pass pass;
    int chain = 0;
  };
  std::vector<Found> passes_, track_passes_;
  // The running mean of frames (add_to_mean: this frame into it, once; whether it holds two),
  // and a region of it searched through the low-contrast stage.
  bool add_to_mean(const GrayView& image);
  int search_mean(int x0, int y0, int w, int h, double decimate, const ContrastStage& stage);
  // The region of the mean of frames into average_ (CV_32F); how many frames it holds.
  int mean_region(int x0, int y0, int w, int h);
  std::vector<cv::Mat> mean_ring_;  // the frames in the mean (CV_8U), frame k in slot k % size
  std::vector<double> mean_noise_;   // their noise sigmas, in the same slots
  std::vector<bool> mean_unseen_;    // whether each was told wanted_out_of_view, likewise
  bool unseen_ = false;              // this frame's wanted_out_of_view
  bool mean_unseen() const;          // every frame in the mean was
  cv::Mat mean_sum_, average_;       // their sum; a searched region of their mean (CV_32F)
  bool mean_has_frame_ = false;      // this frame is in the mean
  int average_frames_ = 0;           // frames added since the mean began (0: none)
  int own_frames_ = 0;               // frames in a row in it with the tags found without it
  std::vector<Detection> mean_anchors_;  // each tag where it was first found since it began
  std::vector<Window> windows_;
  FrameStats stats_;
  ContrastNormaliser normaliser_;
  cv::Mat acquire_grey_, acquire_smoothed_;  // the image acquired from as CV_32F, and smoothed
  cv::Mat track_smoothed_;                   // a tracked window, smoothed (smoothed_window)
  cv::Mat track_kernel_;                     // its 1-D Gaussian, for track_sigma_
  double track_sigma_ = -1.0;
  cv::Mat mean_grey_;                        // the mean of frames in 8 bits
  std::vector<uint8_t> normalised_;
  Camera camera_;
  bool has_camera_ = false;
  bool pose_ = false;  // this frame's: estimate_pose with a camera of the image's size
};

}  // namespace caves_vision
