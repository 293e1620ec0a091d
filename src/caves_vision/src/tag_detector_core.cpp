// libapriltag wrapper with region-of-interest tracking (tag_detector_core.hpp).
#include "caves_vision/tag_detector_core.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "caves_vision/dark_squares.hpp"
#include "caves_vision/edge_fit.hpp"

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/common/matd.h>
#include <apriltag/apriltag_pose.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>
}

namespace caves_vision {
namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

const FamilyEntry kFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
};

const FamilyEntry* find_family(const std::string& name) {
  const auto* f = std::find_if(std::begin(kFamilies), std::end(kFamilies),
                               [&](const FamilyEntry& e) { return name == e.name; });
  return f == std::end(kFamilies) ? nullptr : f;
}

// libapriltag puts the centre of the top-left pixel at (0.5, 0.5); ours is at (0, 0).
constexpr double kPixelOrigin = 0.5;

// The low-contrast stage's compression for a backlit tag (contrast.hpp): in tracked windows
// after the default's.
constexpr double kBacklitCompress = 15.0;

// A tag36h11's black square is this many bit cells wide.
constexpr double kCellsAcross = 8.0;

// The low-contrast passes' window: this many tag diagonals (the tag, its white border of a
// cell on each side, 10/8 of the black square, and some room) plus the motion.
constexpr double kContrastWindowScale = 1.6;

// The code check's least contrast, in sigmas of the cells' scatter about their planes
// (code_check.hpp). Where the tag is not, the two planes' difference scatters by about
// sigma sqrt(1 / n_white + 1 / n_black) ~ sigma / 3.6 (tag36h11's 64 cells of the black square),
// so 2 sigmas are 7 of that scatter, above the most seen on tag-free murky frames (6.2,
// docs/vision.md); the code (at most max_hamming bits wrong) decides the rest. 4 sigmas (a data
// cell 2 sigmas from its threshold) refused tags whose code read without a bit wrong.
constexpr double kCodeMinSigmas = 2.0;

// Acquisition by the code (dark_squares.hpp): a candidate is read in its best order at its own
// corners first and kept if at most this many of the 36 bits are wrong (a square half a cell off
// still reads most of them; content that is not the tag gets about half of them wrong); then
// its edges are fitted and the code, shifted as a tracked tag's, must read with no bit wrong.
// Content that is not the tag passes with about 0.55^36 ~ 5e-10 per place and order
// (code_check.hpp), times the 25 places, 8 orders and ~160 candidates of a frame: ~2e-5 a frame.
constexpr int kAcquireLooseHamming = 8;
// Tracking by the edges (docs/vision.md, "Tracking by the edges"). The edge fit's rounds from the
// predicted corners: each round's reach is centred on the last round's edges, so an offset start
// settles over several (three rounds left the corners of U's view at c r 3 a median 1.9 px and
// up to 7 px off, twelve 1.3 px and 3.0, as libapriltag's corners fitted again). The most a corner
// may move against the others between two frames, in bit cells: half a cell, the tag turning
// 5 degrees or growing 9 % in a frame. The code read at the fitted corners with no bit wrong and
// 10 sigmas of contrast, for as many frames in a row as it holds. In fainter water the noise's
// gradient weighs on the whole of each edge point's reach and pulls its centroid towards the
// reach's middle, that is towards the predicted start, so a fit settles short of the edge and a
// chain of fits from fits walks (U's view in murky_pond at 3-6 sigmas: 4-5 px off over about 15
// frames, ~0.3 px a frame, then lost), where the passes find the corners afresh. So from 6 to 10
// sigmas a tag is followed by its edges at most 3 frames in a row (a walk of under a pixel, the
// passes' own median error there), then found by the passes; under 6 sigmas not at all (allowed
// from 4 sigmas, the chains' corners were up to 6-7 px off; docs/vision.md).
constexpr int kEdgeTrackRounds = 12;
constexpr double kEdgeTrackShapeCells = 0.5;
constexpr double kEdgeTrackMinSigmas = 10.0;
constexpr double kEdgeChainMinSigmas = 6.0;
constexpr int kEdgeChainFrames = 3;

// Below this many decimated pixels a search runs single-threaded (thread start-up costs more).
constexpr double kThreadedMinPixels = 40000.0;

double distance(const Point& p, const Point& q) { return std::hypot(p.x - q.x, p.y - q.y); }

// The tag of `among` with d's id nearest to d, or null.
const Detection* nearest_same_id(const std::vector<Detection>& among, const Detection& d) {
  auto nearer = [&d](const Detection* nearest, const Detection& t) {
    return t.id == d.id && (!nearest || distance(t.centre, d.centre) <
                                            distance(nearest->centre, d.centre)) ? &t : nearest;
  };
  return std::accumulate(among.begin(), among.end(), static_cast<const Detection*>(nullptr),
                         nearer);
}

// Frees a matrix returned by libapriltag: one calloc block (Debian 12's 3.3 does not export
// matd_destroy).
void free_matrix(matd_t* m) { std::free(m); }

// A tag found by its code (code_check.hpp): its corners, margin and bit errors; no pose.
Detection from_code(int id, const CodeMatch& m) {
  Detection d;
  d.id = id;
  for (int k = 0; k < 4; ++k) d.corners[k] = {m.corners[2 * k], m.corners[2 * k + 1]};
  d.decision_margin = static_cast<float>(m.margin);
  d.hamming = m.hamming;
  fill_geometry(d);
  return d;
}

// The black square's edges fitted from a code match's place on `smoothed` (the image's region
// at (x0, y0), smoothed; edge_fit.hpp), and the match at those corners if the code reads at
// exactly them (no shift), else the match as it was: the code's shifts settle on the best margin
// within a quarter cell, the edges on the tag itself, so a still tag's corners do not walk.
CodeMatch at_fitted_edges(const CodeCheck& check, const GrayView& image, const cv::Mat& smoothed,
                          int x0, int y0, int cells_across, const CodeMatch& m, int max_hamming) {
  std::array<double, 8> corners = m.corners;
  for (int k = 0; k < 4; ++k) corners[2 * k] -= x0, corners[2 * k + 1] -= y0;
  if (!fit_edges(smoothed, cells_across, corners)) return m;
  for (int k = 0; k < 4; ++k) corners[2 * k] += x0, corners[2 * k + 1] += y0;
  const CodeMatch fitted = check.at(image.data, image.width, image.height, image.stride, corners,
                                    max_hamming, kCodeMinSigmas);
  return fitted.found ? fitted : m;
}

// A detection of the low-contrast stage with its black square fitted again on the linear
// (smoothed, unstretched) region it was found in (edge_fit.hpp): its corners, centre and
// homography, so that the pose follows the fitted corners.
void refit_on_linear(apriltag_detection_t* det, const cv::Mat& linear, int cells_across) {
  std::array<double, 8> corners;
  for (int k = 0; k < 4; ++k) {
    corners[2 * k] = det->p[k][0] - kPixelOrigin;
    corners[2 * k + 1] = det->p[k][1] - kPixelOrigin;
  }
  if (!fit_edges(linear, cells_across, corners)) return;
  // p[0..3] are the tag's (-1, 1), (1, 1), (1, -1), (-1, -1) through H (libapriltag's
  // apriltag.c, the detection's corners)
  std::vector<cv::Point2f> tag{{-1.f, 1.f}, {1.f, 1.f}, {1.f, -1.f}, {-1.f, -1.f}}, image;
  for (int k = 0; k < 4; ++k) {
    det->p[k][0] = corners[2 * k] + kPixelOrigin;
    det->p[k][1] = corners[2 * k + 1] + kPixelOrigin;
    image.emplace_back(static_cast<float>(det->p[k][0]), static_cast<float>(det->p[k][1]));
  }
  const cv::Matx33d h(cv::getPerspectiveTransform(tag, image));
  for (int i = 0; i < 9; ++i) MATD_EL(det->H, i / 3, i % 3) = h(i / 3, i % 3);
  det->c[0] = h(0, 2) / h(2, 2);
  det->c[1] = h(1, 2) / h(2, 2);
}

}  // namespace

std::string validate(const DetectorParams& p) {
  std::ostringstream err;
  if (!find_family(p.family)) {
    err << "family: unknown tag family '" << p.family << "' (known:";
    for (const auto& f : kFamilies) err << " " << f.name;
    err << ")";
  } else if (!(p.decimate >= 1.0) || p.decimate > 8.0) {
    err << "decimate: must be in [1, 8], got " << p.decimate;
  } else if (!(p.blur >= 0.0) || p.blur > 10.0) {
    err << "blur: must be in [0, 10] px, got " << p.blur;
  } else if (p.min_white_black_diff < 0 || p.min_white_black_diff > 255) {
    err << "min_white_black_diff: must be in [0, 255], got " << p.min_white_black_diff;
  } else if (!(p.decode_sharpening >= 0.0) || p.decode_sharpening > 10.0) {
    err << "decode_sharpening: must be in [0, 10], got " << p.decode_sharpening;
  } else if (!std::isfinite(p.min_decision_margin) || p.min_decision_margin < 0.0) {
    err << "min_decision_margin: must be >= 0, got " << p.min_decision_margin;
  } else if (p.max_hamming < 0 || p.max_hamming > 3) {
    err << "max_hamming: must be 0, 1, 2 or 3, got " << p.max_hamming;
  } else if (p.threads < 1 || p.threads > 64) {
    err << "threads: must be in [1, 64], got " << p.threads;
  } else if (!(p.roi_scale >= 1.0) || p.roi_scale > 20.0) {
    err << "roi_scale: must be in [1, 20], got " << p.roi_scale;
  } else if (p.roi_min_px < 16) {
    err << "roi_min_px: must be >= 16, got " << p.roi_min_px;
  } else if (!(p.roi_target_side_px >= 8.0)) {
    err << "roi_target_side_px: must be >= 8, got " << p.roi_target_side_px;
  } else if (!(p.low_contrast_smoothing_px >= 0.0) || p.low_contrast_smoothing_px > 10.0) {
    err << "low_contrast_smoothing_px: must be in [0, 10], got " << p.low_contrast_smoothing_px;
  } else if (!(p.low_contrast_scale_px >= 2.0) || p.low_contrast_scale_px > 200.0) {
    err << "low_contrast_scale_px: must be in [2, 200], got " << p.low_contrast_scale_px;
  } else if (!(p.low_contrast_noise_sigmas >= 0.0) || p.low_contrast_noise_sigmas > 100.0) {
    err << "low_contrast_noise_sigmas: must be in [0, 100], got " << p.low_contrast_noise_sigmas;
  } else if (p.low_contrast_frames < 1 || p.low_contrast_frames > 64) {
    err << "low_contrast_frames: must be in [1, 64], got " << p.low_contrast_frames;
  } else if (p.estimate_pose && !(p.tag_size_m > 0.0)) {
    err << "tag_size_m: must be > 0 to estimate the pose, got " << p.tag_size_m;
  } else {
    const auto negative = std::find_if(p.id_whitelist.begin(), p.id_whitelist.end(),
                                       [](int id) { return id < 0; });
    if (negative != p.id_whitelist.end()) err << "id_whitelist: ids are >= 0, got " << *negative;
  }
  return err.str();
}

namespace {

bool parse_number(const std::string& text, double& out) {
  size_t used = 0;
  try {
    out = std::stod(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == text.size() && std::isfinite(out);
}

bool parse_bool(const std::string& text, bool& out) {
  const bool yes = text == "true" || text == "True" || text == "1";
  const bool no = text == "false" || text == "False" || text == "0";
  if (yes || no) out = yes;
  return yes || no;
}

}  // namespace

std::string set_param(DetectorParams& p, const std::string& key, const std::string& value) {
  double number = 0.0;
  bool flag = false;
  auto real = [&](double& field) {
    if (!parse_number(value, number)) return key + ": not a number: '" + value + "'";
    field = number;
    return std::string();
  };
  auto whole = [&](int& field) {
    if (!parse_number(value, number) || number != std::floor(number) || std::abs(number) > 1e9) {
      return key + ": not an integer: '" + value + "'";
    }
    field = static_cast<int>(number);
    return std::string();
  };
  auto boolean = [&](bool& field) {
    if (!parse_bool(value, flag)) return key + ": expected true or false, got '" + value + "'";
    field = flag;
    return std::string();
  };
  if (key == "family") return (p.family = value), std::string();
  if (key == "id_whitelist") {
    p.id_whitelist.clear();
    std::stringstream items(value);
    std::string item;
    while (std::getline(items, item, ',')) {
      if (!parse_number(item, number) || number != std::floor(number) || std::abs(number) > 1e9) {
        return key + ": not a list of integers: '" + value + "'";
      }
      p.id_whitelist.push_back(static_cast<int>(number));
    }
    return std::string();
  }
  if (key == "decimate") return real(p.decimate);
  if (key == "blur") return real(p.blur);
  if (key == "min_white_black_diff") return whole(p.min_white_black_diff);
  if (key == "refine_edges") return boolean(p.refine_edges);
  if (key == "decode_sharpening") return real(p.decode_sharpening);
  if (key == "min_decision_margin") return real(p.min_decision_margin);
  if (key == "max_hamming") return whole(p.max_hamming);
  if (key == "threads") return whole(p.threads);
  if (key == "roi_tracking") return boolean(p.roi_tracking);
  if (key == "estimate_pose") return boolean(p.estimate_pose);
  if (key == "tag_size_m") return real(p.tag_size_m);
  if (key == "low_contrast") return boolean(p.low_contrast);
  if (key == "low_contrast_smoothing_px") return real(p.low_contrast_smoothing_px);
  if (key == "low_contrast_scale_px") return real(p.low_contrast_scale_px);
  if (key == "low_contrast_noise_sigmas") return real(p.low_contrast_noise_sigmas);
  if (key == "low_contrast_frames") return whole(p.low_contrast_frames);
  if (key == "code_tracking") return boolean(p.code_tracking);
  if (key == "code_acquisition") return boolean(p.code_acquisition);
  if (key == "low_contrast_spread") return boolean(p.low_contrast_spread);
  return key + ": unknown detector parameter";
}

void fill_geometry(Detection& d) {
  const auto& [a, b, c, dd] = d.corners;
  d.centre = {(a.x + b.x + c.x + dd.x) / 4.0, (a.y + b.y + c.y + dd.y) / 4.0};
  d.side_px = (distance(a, b) + distance(b, c) + distance(c, dd) + distance(dd, a)) / 4.0;
  d.diagonal_px = (distance(a, c) + distance(b, dd)) / 2.0;
  // psi_C from the two edges along the tag's x axis, a->b and d->c (as caves_control does).
  d.yaw_rad = std::atan2((b.y - a.y) + (c.y - dd.y), (b.x - a.x) + (c.x - dd.x));
}

struct TagDetectorCore::Impl {
  const FamilyEntry* entry = nullptr;
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
  // cells across the black square where a white margin a cell wide frames it (tag36h11, 25h9,
  // 16h5), which edge_fit.hpp needs; 0 for the families with data bits outside the border
  int framed_cells = 0;
  ~Impl() {
    if (detector) apriltag_detector_destroy(detector);
    if (family) entry->destroy(family);
  }
};

TagDetectorCore::TagDetectorCore(const DetectorParams& params)
    : params_(params), impl_(std::make_unique<Impl>()) {
  const std::string error = validate(params);
  if (!error.empty()) throw std::invalid_argument(error);
  impl_->entry = find_family(params.family);
  impl_->family = impl_->entry->create();
  const apriltag_family_t* family = impl_->family;
  if (!family->reversed_border && family->total_width == family->width_at_border + 2) {
    impl_->framed_cells = family->width_at_border;
  }
  impl_->detector = apriltag_detector_create();
  apriltag_detector_add_family_bits(impl_->detector, impl_->family, params.max_hamming);
  apriltag_detector_t* td = impl_->detector;
  td->quad_decimate = static_cast<float>(params.decimate);
  td->quad_sigma = static_cast<float>(params.blur);
  td->qtp.min_white_black_diff = params.min_white_black_diff;
  td->refine_edges = params.refine_edges;
  td->decode_sharpening = params.decode_sharpening;
  td->nthreads = params.threads;
  // OpenCV's pool (the low-contrast stage's filters) gets the same threads: on a tracked window
  // its workers cost more CPU than they share out (docs/vision.md). Process-wide, as OpenCV's.
  cv::setNumThreads(params.threads);
  detections_.reserve(16);
  tracks_.reserve(16);
  motion_.reserve(16);
  windows_.reserve(16);
}

TagDetectorCore::~TagDetectorCore() = default;

Camera camera_from_info(const std::array<double, 9>& K, int width, int height, int binning_x,
                        int binning_y, int roi_x, int roi_y, int roi_width, int roi_height) {
  const int bx = std::max(1, binning_x), by = std::max(1, binning_y);
  const bool roi = roi_width > 0 && roi_height > 0;
  Camera camera;
  camera.fx = K[0] / bx;
  camera.fy = K[4] / by;
  // pixel centres at integer coordinates (docs/frames.md): binned pixel i is the mean of
  // pixels b*i .. b*i + b - 1, centred at b*i + (b - 1) / 2
  camera.cx = (K[2] - (roi ? roi_x : 0) + 0.5) / bx - 0.5;
  camera.cy = (K[5] - (roi ? roi_y : 0) + 0.5) / by - 0.5;
  camera.width = (roi ? roi_width : width) / bx;
  camera.height = (roi ? roi_height : height) / by;
  return camera;
}

void TagDetectorCore::set_camera(const Camera& camera) {
  camera_ = camera;
  has_camera_ = camera.fx > 0.0 && camera.fy > 0.0 && std::isfinite(camera.fx) &&
                std::isfinite(camera.fy) && std::isfinite(camera.cx) && std::isfinite(camera.cy) &&
                camera.width > 0 && camera.height > 0;
}

bool TagDetectorCore::accepted(int id, float margin, int hamming) const {
  if (margin < params_.min_decision_margin || hamming > params_.max_hamming) return false;
  const auto& w = params_.id_whitelist;
  return w.empty() || std::find(w.begin(), w.end(), id) != w.end();
}

bool TagDetectorCore::found_in(const Window& w) const {
  return std::any_of(detections_.begin(), detections_.end(), [&w](const Detection& d) {
    return d.id == w.id && d.centre.x >= w.x0 && d.centre.x < w.x1 && d.centre.y >= w.y0 &&
           d.centre.y < w.y1;
  });
}

bool TagDetectorCore::missing(int id) const {
  // Two tags of one id (two faces of a cube): one found does not find the other.
  return std::none_of(detections_.begin(), detections_.end(),
                      [id](const Detection& d) { return d.id == id; }) ||
         std::any_of(windows_.begin(), windows_.end(),
                     [&](const Window& w) { return w.id == id && !found_in(w); });
}

bool TagDetectorCore::every_wanted_tag_found() const {
  // Without a whitelist any tag may be missing still.
  const auto& w = params_.id_whitelist;
  return !w.empty() && std::none_of(w.begin(), w.end(), [&](int id) { return missing(id); });
}

bool TagDetectorCore::duplicate(const Detection& candidate) const {
  // The same tag found by a window and then by the full frame (or by two windows).
  return std::any_of(detections_.begin(), detections_.end(), [&](const Detection& d) {
    return d.id == candidate.id && distance(d.centre, candidate.centre) < d.side_px / 2.0;
  });
}

int TagDetectorCore::search(const uint8_t* data, int w, int h, int stride, int x0, int y0,
                            double decimate, const cv::Mat* linear) {
  if (w / decimate < kMinDecimatedSidePx || h / decimate < kMinDecimatedSidePx) return 0;
  const size_t before = detections_.size();
  image_u8_t view = {w, h, stride, const_cast<uint8_t*>(data)};
  apriltag_detector_t* td = impl_->detector;
  td->quad_decimate = static_cast<float>(decimate);
  // Worker threads only pay off on large images: small windows run on the calling thread.
  const double decimated_px = static_cast<double>(w) * h / (decimate * decimate);
  td->nthreads = decimated_px < kThreadedMinPixels ? 1 : params_.threads;
  zarray_t* found = apriltag_detector_detect(td, &view);
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* det;
    zarray_get(found, i, &det);
    if (!accepted(det->id, det->decision_margin, det->hamming)) continue;
    if (linear && impl_->framed_cells > 0) refit_on_linear(det, *linear, impl_->framed_cells);
    Detection d;
    d.id = det->id;
    d.decision_margin = det->decision_margin;
    d.hamming = det->hamming;
    // libapriltag's p[0..3] are lower-left, lower-right, upper-right, upper-left: d, c, b, a.
    for (int k = 0; k < 4; ++k) {
      d.corners[3 - k] = {det->p[k][0] + x0 - kPixelOrigin, det->p[k][1] + y0 - kPixelOrigin};
    }
    fill_geometry(d);
    if (duplicate(d)) continue;
    if (pose_) {
      // estimate_tag_pose works in libapriltag's pixel convention: shift the detection into the
      // full image first.
      for (int k = 0; k < 4; ++k) {
        det->p[k][0] += x0;
        det->p[k][1] += y0;
      }
      det->c[0] += x0;
      det->c[1] += y0;
      apriltag_detection_info_t info = {det, params_.tag_size_m, camera_.fx, camera_.fy,
                                        camera_.cx + kPixelOrigin, camera_.cy + kPixelOrigin};
      apriltag_pose_t pose = {nullptr, nullptr};
      estimate_tag_pose(&info, &pose);
      if (pose.R && pose.t) {
        std::copy(pose.R->data, pose.R->data + 9, d.rotation.begin());
        std::copy(pose.t->data, pose.t->data + 3, d.translation.begin());
        d.has_pose = true;
      }
      free_matrix(pose.R);
      free_matrix(pose.t);
    }
    detections_.push_back(d);
    passes_.push_back({pass_});
  }
  apriltag_detections_destroy(found);
  return static_cast<int>(detections_.size() - before);
}

int TagDetectorCore::search_normalised(const GrayView& image, int x0, int y0, int w, int h,
                                       double decimate, const ContrastStage& stage) {
  if (w / decimate < kMinDecimatedSidePx || h / decimate < kMinDecimatedSidePx) return 0;
  const uint8_t* data = image.data + static_cast<size_t>(y0) * image.stride + x0;
  const cv::Mat region(h, w, CV_8U, const_cast<uint8_t*>(data), static_cast<size_t>(image.stride));
  normaliser_.run(region, noise_sigma(data, w, h, image.stride), stage, normalised_);
  stats_.low_contrast_searches++;
  return search(normalised_.data(), w, h, w, x0, y0, decimate, &normaliser_.smoothed());
}

bool TagDetectorCore::add_to_mean(const GrayView& image) {
  // The mean of the last frames in which nothing was found (the searching robot holds still
  // relative to the other, or the tag would have moved into view elsewhere), or in which the tag
  // was found only in the mean or, still, since (detect()): the noise falls as 1/sqrt(frames)
  // while the tag stays. A box
  // mean over a ring of the last low_contrast_frames frames, so that a tag gone from view is
  // gone from the mean within that many frames. Each frame enters once; whether it holds two.
  if (mean_has_frame_) return average_frames_ >= 2;
  mean_has_frame_ = true;
  const cv::Mat frame(image.height, image.width, CV_8U, const_cast<uint8_t*>(image.data),
                      static_cast<size_t>(image.stride));
  const int capacity = params_.low_contrast_frames;
  if (mean_sum_.size() != frame.size()) average_frames_ = 0;
  if (average_frames_ == 0) {
    own_frames_ = 0;
    mean_anchors_.clear();
    mean_sum_ = cv::Mat::zeros(frame.size(), CV_32F);
    mean_ring_.resize(static_cast<size_t>(capacity));
    mean_noise_.assign(static_cast<size_t>(capacity), 0.0);
    mean_unseen_.assign(static_cast<size_t>(capacity), false);
  }
  cv::Mat& slot = mean_ring_[static_cast<size_t>(average_frames_ % capacity)];
  // sums of at most 64 frames of 8 bits: exact in float
  if (average_frames_ >= capacity) cv::subtract(mean_sum_, slot, mean_sum_, cv::noArray(), CV_32F);
  frame.copyTo(slot);
  cv::add(mean_sum_, slot, mean_sum_, cv::noArray(), CV_32F);
  mean_noise_[static_cast<size_t>(average_frames_ % capacity)] =
      noise_sigma(image.data, image.width, image.height, image.stride);
  mean_unseen_[static_cast<size_t>(average_frames_ % capacity)] = unseen_;
  average_frames_++;
  return average_frames_ >= 2;
}

bool TagDetectorCore::mean_unseen() const {
  const int n = std::min(average_frames_, params_.low_contrast_frames);
  return n > 0 && std::all_of(mean_unseen_.begin(), mean_unseen_.begin() + n,
                              [](bool unseen) { return unseen; });
}

int TagDetectorCore::mean_region(int x0, int y0, int w, int h) {
  const int n = std::min(average_frames_, params_.low_contrast_frames);
  mean_sum_(cv::Rect(x0, y0, w, h)).convertTo(average_, CV_32F, 1.0 / n);
  return n;
}

int TagDetectorCore::search_mean(int x0, int y0, int w, int h, double decimate,
                                 const ContrastStage& stage) {
  // With the stage's own curve (k = 3): k = 15 here lost recall on the murky photographs and
  // changed nothing in U's backlit view (docs/vision.md).
  if (w / decimate < kMinDecimatedSidePx || h / decimate < kMinDecimatedSidePx) return 0;
  const int n = mean_region(x0, y0, w, h);
  double noise = 0.0;
  for (int k = 0; k < n; ++k) noise += mean_noise_[static_cast<size_t>(k)] / n;
  pass_ = Pass::kMean;
  normaliser_.run(average_, noise / std::sqrt(static_cast<double>(n)), stage, normalised_);
  stats_.low_contrast_searches++;
  stats_.averaged_frames = n;
  return search(normalised_.data(), w, h, w, x0, y0, decimate, &normaliser_.smoothed());
}

int TagDetectorCore::search_window(const GrayView& image, const Window& w) {
  // The pass that found the tag last frame first (the water and the light change slowly), then
  // the others in order: plain, the low-contrast stage, the same for a backlit tag (contrast.hpp).
  // A tag found only in the mean of frames is looked for there first, this frame added to it;
  // any other, while a mean is under way (detect(), below), there last.
  const int ww = w.x1 - w.x0, wh = w.y1 - w.y0;
  const Pass first = w.pass == Pass::kCode ? Pass::kPlain : w.pass;
  const Pass order[] = {first, Pass::kPlain, Pass::kContrast, Pass::kBacklit, Pass::kMean};
  bool tried[kPasses] = {};
  for (const Pass p : order) {
    if (tried[static_cast<int>(p)] || (p != Pass::kPlain && !params_.low_contrast)) continue;
    if (p == Pass::kMean && p != first && average_frames_ == 0) continue;
    tried[static_cast<int>(p)] = true;
    pass_ = p;
    int added = 0;
    if (p == Pass::kMean) {
      if (add_to_mean(image)) {
        added = search_mean(w.nx0, w.ny0, w.nx1 - w.nx0, w.ny1 - w.ny0, w.decimate,
                            window_stage(w));
      }
    } else if (p == Pass::kPlain) {
      added = search(image.data + static_cast<size_t>(w.y0) * image.stride + w.x0, ww, wh,
                     image.stride, w.x0, w.y0, w.decimate);
    } else {
      ContrastStage stage = window_stage(w);
      if (p == Pass::kBacklit) stage.compress = kBacklitCompress;
      added = search_normalised(image, w.nx0, w.ny0, w.nx1 - w.nx0, w.ny1 - w.ny0, w.decimate,
                                stage);
    }
    if (added > 0) return added;
  }
  return 0;
}

const CodeCheck& TagDetectorCore::code_check(int id) {
  for (const auto& [known, check] : code_checks_) {
    if (known == id) return check;
  }
  apriltag_family_t* family = impl_->family;
  image_u8_t* drawn = apriltag_to_image(family, id);  // the white margin included
  std::vector<uint8_t> bitmap(static_cast<size_t>(drawn->width) * drawn->height);
  for (int y = 0; y < drawn->height; ++y) {
    std::copy(drawn->buf + static_cast<size_t>(y) * drawn->stride,
              drawn->buf + static_cast<size_t>(y) * drawn->stride + drawn->width,
              bitmap.begin() + static_cast<size_t>(y) * drawn->width);
  }
  const int total = drawn->width;
  std::free(drawn->buf);  // two calloc blocks (Debian 12's 3.3 does not export image_u8_destroy)
  std::free(drawn);
  code_checks_.emplace_back(
      id, CodeCheck(std::move(bitmap), total, (total - family->width_at_border) / 2));
  return code_checks_.back().second;
}

std::array<double, 8> TagDetectorCore::predicted(const Window& w) const {
  const Detection& track = tracks_[w.track];
  const Point motion = w.track < static_cast<int>(motion_.size()) ? motion_[w.track] : Point{};
  std::array<double, 8> corners;
  for (int k = 0; k < 4; ++k) {
    corners[2 * k] = track.corners[k].x + motion.x;
    corners[2 * k + 1] = track.corners[k].y + motion.y;
  }
  return corners;
}

const cv::Mat& TagDetectorCore::smoothed_window(const GrayView& image, const Window& w) {
  const cv::Mat frame(image.height, image.width, CV_8U, const_cast<uint8_t*>(image.data),
                      static_cast<size_t>(image.stride));
  // G_sigma straight from the 8-bit window into floats, its kernel cut at 3 sigma as OpenCV's
  // GaussianBlur cuts it for 8-bit images (the tails beyond hold 0.27 % of the weight); the
  // window's border mirrored (BORDER_ISOLATED: the pixels outside it are not read).
  const double sigma = window_stage(w).smoothing_px;
  if (sigma != track_sigma_) {
    track_kernel_ = cv::getGaussianKernel(2 * static_cast<int>(std::ceil(3.0 * sigma)) + 1, sigma,
                                          CV_32F);
    track_sigma_ = sigma;
  }
  cv::sepFilter2D(frame(cv::Rect(w.nx0, w.ny0, w.nx1 - w.nx0, w.ny1 - w.ny0)), track_smoothed_,
                  CV_32F, track_kernel_, track_kernel_, cv::Point(-1, -1), 0.0,
                  cv::BORDER_REFLECT_101 | cv::BORDER_ISOLATED);
  return track_smoothed_;
}

bool TagDetectorCore::track_by_edges(const GrayView& image, const Window& w) {
  if (impl_->framed_cells <= 0 || w.pass == Pass::kMean) return false;
  const std::array<double, 8> prediction = predicted(w);
  std::array<double, 8> corners = prediction;
  for (int k = 0; k < 4; ++k) corners[2 * k] -= w.nx0, corners[2 * k + 1] -= w.ny0;
  if (!fit_edges(smoothed_window(image, w), impl_->framed_cells, corners, kEdgeTrackRounds)) {
    return false;
  }
  for (int k = 0; k < 4; ++k) corners[2 * k] += w.nx0, corners[2 * k + 1] += w.ny0;
  // The image of the tag moves almost rigidly from one frame to the next: each corner within
  // kEdgeTrackShapeCells of the prediction once the square's mean shift is taken out.
  double mx = 0.0, my = 0.0;
  for (int k = 0; k < 4; ++k) {
    mx += (corners[2 * k] - prediction[2 * k]) / 4.0;
    my += (corners[2 * k + 1] - prediction[2 * k + 1]) / 4.0;
  }
  const double cell = w.side_px / impl_->framed_cells;
  for (int k = 0; k < 4; ++k) {
    if (std::hypot(corners[2 * k] - prediction[2 * k] - mx,
                   corners[2 * k + 1] - prediction[2 * k + 1] - my) > kEdgeTrackShapeCells * cell) {
      return false;
    }
  }
  const CodeMatch m = code_check(w.id).at(image.data, image.width, image.height, image.stride,
                                          corners, params_.max_hamming, kCodeMinSigmas);
  // at 6 to 10 sigmas only kEdgeChainFrames frames in a row, then the passes again
  const double least = w.chain < kEdgeChainFrames ? kEdgeChainMinSigmas : kEdgeTrackMinSigmas;
  if (!m.found || m.hamming > 0 || m.sigmas < least) return false;
  const Detection d = from_code(w.id, m);
  if (duplicate(d)) return false;
  detections_.push_back(d);
  passes_.push_back({w.pass, m.sigmas < kEdgeTrackMinSigmas ? w.chain + 1 : 0});
  stats_.edge_tracks++;
  return true;
}

bool TagDetectorCore::match_code(const GrayView& image, const Window& w) {
  const CodeCheck& check = code_check(w.id);
  CodeMatch m = check.find(image.data, image.width, image.height, image.stride, predicted(w),
                           params_.max_hamming, kCodeMinSigmas);
  if (!m.found) return false;
  // the edges on the window smoothed as its stage smooths it
  if (impl_->framed_cells > 0) {
    m = at_fitted_edges(check, image, smoothed_window(image, w), w.nx0, w.ny0,
                        impl_->framed_cells, m, params_.max_hamming);
  }
  const Detection d = from_code(w.id, m);
  if (duplicate(d)) return false;
  detections_.push_back(d);
  passes_.push_back({Pass::kCode});
  stats_.code_matches++;
  return true;
}

void TagDetectorCore::acquire_by_code(const GrayView& image, Pass pass) {
  const int cells = impl_->framed_cells;
  if (cells <= 0) return;  // the edge fit needs the black square framed by a white margin
  const cv::Mat frame(image.height, image.width, CV_8U, const_cast<uint8_t*>(image.data),
                      static_cast<size_t>(image.stride));
  frame.convertTo(acquire_grey_, CV_32F);
  const double smoothing = params_.low_contrast_smoothing_px;
  if (smoothing > 0.0) {
    cv::GaussianBlur(acquire_grey_, acquire_smoothed_, cv::Size(), smoothing);
  } else {
    acquire_grey_.copyTo(acquire_smoothed_);
  }
  const double noise = noise_sigma(image.data, image.width, image.height, image.stride);
  const std::vector<std::array<double, 8>> squares =
      dark_squares(acquire_smoothed_, smoothing, noise);
  // each square's cells in its 8 orders, sampled once for all the ids (their checks share the
  // family's size and border); the squares partly outside the image left out
  std::vector<CodeCheck::Orders> places;
  if (!params_.id_whitelist.empty()) {
    const CodeCheck& any_id = code_check(params_.id_whitelist.front());
    for (const auto& square : squares) {
      places.emplace_back();
      if (!any_id.orders(image.data, image.width, image.height, image.stride, square,
                         places.back())) {
        places.pop_back();
      }
    }
  }
  for (const int id : params_.id_whitelist) {
    if (!missing(id)) continue;
    const CodeCheck& check = code_check(id);
    auto read = [&](std::array<double, 8> corners) {
      if (!fit_edges(acquire_smoothed_, cells, corners)) return CodeMatch{};
      return check.find(image.data, image.width, image.height, image.stride, corners, 0,
                        kCodeMinSigmas);
    };
    // the best reading of each place (a square found at several smoothings and boxes)
    std::vector<Detection> found;
    for (const auto& place : places) {
      const CodeMatch oriented = check.orient(place, kAcquireLooseHamming, 0.0);
      if (!oriented.found) continue;
      const CodeMatch m = read(oriented.corners);
      if (!m.found) continue;
      const Detection d =
          from_code(id, at_fitted_edges(check, image, acquire_smoothed_, 0, 0, cells, m, 0));
      auto same = std::find_if(found.begin(), found.end(), [&](const Detection& o) {
        return distance(o.centre, d.centre) < o.side_px / 2.0;
      });
      if (same == found.end()) {
        found.push_back(d);
      } else if (d.decision_margin > same->decision_margin) {
        *same = d;
      }
    }
    for (const Detection& d : found) {
      if (duplicate(d)) continue;  // a tag of this id found by the passes
      detections_.push_back(d);
      passes_.push_back({pass});
      stats_.code_acquired++;
    }
  }
}

void TagDetectorCore::search_whole(const GrayView& image) {
  ContrastStage stage;
  stage.smoothing_px = params_.low_contrast_smoothing_px;
  stage.scale_px = params_.low_contrast_scale_px;
  stage.noise_sigmas = params_.low_contrast_noise_sigmas;
  // The stages: the frame normalised, the mean of frames normalised, acquisition by the code in
  // the frame and in the mean. Every frame all of them; once the tags have been missing from
  // low_contrast_frames frames in a row searched with all of them (the mean then spans frames
  // that were all searched whole), with low_contrast_spread one a frame, in turn: each image is
  // then searched by each stage at most 3 frames late (docs/vision.md, "Lost: the stages in
  // turn").
  const bool means = params_.low_contrast_frames > 1;
  const bool acquire = params_.code_acquisition && !params_.id_whitelist.empty();
  const std::array<bool, kWholeStages> used{true, means, acquire, acquire && means};
  int turn = -1;  // all
  if (params_.low_contrast_spread && lost_frames_ >= params_.low_contrast_frames) {
    std::array<int, kWholeStages> order{};
    int n = 0;
    for (int k = 0; k < kWholeStages; ++k) {
      if (used[k]) order[n++] = k;
    }
    turn = order[lost_frames_ % n];
    stats_.in_turn = true;
  }
  // the frame's searches (0, 2) cannot find a tag the frame does not show, nor the mean's (1,
  // 3) one that none of its frames shows (detect()'s wanted_out_of_view)
  auto runs = [&](int s) {
    const bool unseen = s % 2 == 0 ? unseen_ : mean_unseen();
    const bool run = used[s] && (turn < 0 || turn == s) && !unseen;
    stats_.whole_stages += run;
    return run;
  };
  if (runs(0)) {
    pass_ = Pass::kContrast;
    search_normalised(image, 0, 0, image.width, image.height, params_.decimate, stage);
  }
  // the mean only of frames in which nothing was found: one that shows a tag would hold it in the
  // mean for low_contrast_frames frames after it has gone
  const bool mean = detections_.empty() && means && add_to_mean(image);
  if (mean && runs(1)) search_mean(0, 0, image.width, image.height, params_.decimate, stage);
  if (every_wanted_tag_found()) return;
  if (runs(2)) acquire_by_code(image, Pass::kCode);
  if (mean && !every_wanted_tag_found() && runs(3)) {
    // the mean (average_, the whole frame; searched above or not), in 8 bits: its rounding adds
    // noise of 0.29 grey levels, against ~3.4 / sqrt(frames) of the mean's own
    if (turn == 3) mean_region(0, 0, image.width, image.height);
    average_.convertTo(mean_grey_, CV_8U);
    acquire_by_code({mean_grey_.data, mean_grey_.cols, mean_grey_.rows,
                     static_cast<int>(mean_grey_.step)}, Pass::kMean);
  }
}

ContrastStage TagDetectorCore::window_stage(const Window& w) const {
  // Smooth over a quarter of a bit cell (the bits stay readable); black and white within two
  // cells (a cell and its neighbours).
  const double cell = w.side_px / kCellsAcross;
  ContrastStage stage;
  stage.smoothing_px = std::clamp(cell / 4.0, 0.7, 3.0);
  stage.scale_px = std::clamp(2.0 * cell, 4.0, 200.0);
  stage.noise_sigmas = params_.low_contrast_noise_sigmas;
  return stage;
}

const std::vector<Detection>& TagDetectorCore::detect(const GrayView& image,
                                                      bool wanted_out_of_view) {
  detections_.clear();
  mean_has_frame_ = false;
  unseen_ = wanted_out_of_view;
  passes_.clear();
  stats_ = FrameStats{};
  // Intrinsics calibrated at another size would give a pose at the wrong distance (half of it
  // for 640x480 intrinsics on 1280x720 images): no pose then, and the frame says why.
  const bool sized = camera_.width == image.width && camera_.height == image.height;
  pose_ = params_.estimate_pose && has_camera_ && sized;
  stats_.pose_refused = params_.estimate_pose && has_camera_ && !sized;
  if (!image.data || image.width <= 0 || image.height <= 0 || image.stride < image.width) {
    tracks_.clear();
    stats_.too_small = true;
    return detections_;
  }
  if (std::min(image.width, image.height) < kMinImageSidePx ||
      std::min(image.width, image.height) / params_.decimate < kMinDecimatedSidePx) {
    tracks_.clear();
    stats_.too_small = true;
    return detections_;
  }
  // Plan the windows around the predicted centres (last centre + last frame's motion); search
  // them only if that costs less than half a full-frame search (many small tags can make windows
  // at fine decimation dearer than the whole image).
  windows_.clear();
  double window_cost = 0.0;
  if (params_.roi_tracking) {
    for (size_t i = 0; i < tracks_.size(); ++i) {
      const Detection& t = tracks_[i];
      const Point motion = i < motion_.size() ? motion_[i] : Point{};
      const double cx = t.centre.x + motion.x, cy = t.centre.y + motion.y;
      const double half = std::max(params_.roi_min_px / 2.0,
                                   params_.roi_scale * t.diagonal_px / 2.0 +
                                       std::hypot(motion.x, motion.y));
      Window w;
      w.id = t.id;
      w.track = static_cast<int>(i);
      w.side_px = t.side_px;
      const Found found = i < track_passes_.size() ? track_passes_[i] : Found{Pass::kPlain};
      w.pass = found.pass;
      w.chain = found.chain;
      w.x0 = std::max(0, static_cast<int>(std::floor(cx - half)));
      w.y0 = std::max(0, static_cast<int>(std::floor(cy - half)));
      w.x1 = std::min(image.width, static_cast<int>(std::ceil(cx + half)) + 1);
      w.y1 = std::min(image.height, static_cast<int>(std::ceil(cy + half)) + 1);
      // Decimation suited to the tag's size: keep it roi_target_side_px wide after decimation.
      w.decimate = std::clamp(std::floor(t.side_px / params_.roi_target_side_px), 1.0,
                              std::max(1.0, params_.decimate * 2.0));
      // The low-contrast passes cost per pixel: their window holds the tag with its white border
      // (half a diagonal and a quarter) and the motion, not roi_scale diagonals.
      const double near = std::max(params_.roi_min_px / 2.0, kContrastWindowScale *
                                   t.diagonal_px / 2.0 + std::hypot(motion.x, motion.y));
      w.nx0 = std::max(w.x0, static_cast<int>(std::floor(cx - near)));
      w.ny0 = std::max(w.y0, static_cast<int>(std::floor(cy - near)));
      w.nx1 = std::min(w.x1, static_cast<int>(std::ceil(cx + near)) + 1);
      w.ny1 = std::min(w.y1, static_cast<int>(std::ceil(cy + near)) + 1);
      if (w.x1 - w.x0 < 16 || w.y1 - w.y0 < 16) continue;
      window_cost += static_cast<double>(w.x1 - w.x0) * (w.y1 - w.y0) / (w.decimate * w.decimate);
      windows_.push_back(w);
    }
  }
  const double full_cost =
      static_cast<double>(image.width) * image.height / (params_.decimate * params_.decimate);
  bool all_found = !windows_.empty() && windows_.size() == tracks_.size() &&
                   window_cost < 0.5 * full_cost;
  if (all_found) {
    for (const Window& w : windows_) {
      // followed by its edges first; the passes, then its code, where that is not verified
      const bool followed = params_.code_tracking && track_by_edges(image, w);
      if (!followed && search_window(image, w) == 0 && params_.code_tracking) match_code(image, w);
      stats_.roi_searches++;
      stats_.roi_area_px += static_cast<double>(w.x1 - w.x0) * (w.y1 - w.y0);
    }
    // Every tracked tag must be found again inside its window (ids may repeat: match by place).
    all_found = std::all_of(windows_.begin(), windows_.end(),
                            [this](const Window& w) { return found_in(w); });
  }
  if (!params_.roi_tracking || !all_found) {
    stats_.full_frame = true;
    pass_ = Pass::kPlain;
    search(image.data, image.width, image.height, image.stride, 0, 0, params_.decimate);
    if (params_.low_contrast && !every_wanted_tag_found()) search_whole(image);
  }
  // a frame searched whole that still lacks a wanted tag (without a whitelist: any tag)
  const bool lost = stats_.full_frame && (params_.id_whitelist.empty() ? detections_.empty()
                                                                      : !every_wanted_tag_found());
  lost_frames_ = lost ? lost_frames_ + 1 : 0;
  // Motion of each tag from the last frame to this one (its nearest track of the same id), for
  // the next prediction. The vectors keep their capacity: no allocation once warmed up.
  motion_.clear();
  for (const auto& d : detections_) {
    const Detection* track = nearest_same_id(tracks_, d);
    motion_.push_back(track ? Point{d.centre.x - track->centre.x, d.centre.y - track->centre.y}
                            : Point{});
  }
  // While a mean is under way, each tag is held to where it was first found in it (its anchor):
  // one more than half a cell from its anchor has `moved`, as the mean would smear its cells
  // across their neighbours. Against the anchor, not the last frame: a slow drift adds up, while
  // the test's noise stays that of two detections (a still tag's centre jitters by 0.34 of a
  // cell between frames at 3 % transmission, p95 on the test photographs: a quarter of a cell
  // from frame to frame took noise for motion). A tag without an anchor becomes one.
  bool moved = false;
  if (average_frames_ > 0) {
    for (const auto& d : detections_) {
      const Detection* anchor = nearest_same_id(mean_anchors_, d);
      if (!anchor) {
        mean_anchors_.push_back(d);
      } else {
        moved |= distance(anchor->centre, d.centre) > d.side_px / kCellsAcross / 2.0;
      }
    }
  }
  // A tag found only in the mean keeps it (the next frame alone would not show it either), and
  // is reported where the mean's frames saw it. One found in a frame of its own keeps it too, and
  // the frame enters it, while the tags hold still (within half a cell of their anchors: the
  // mean's premise) for fewer than low_contrast_frames frames in a row: a tag just found is
  // often found again only by the mean.
  if (std::any_of(passes_.begin(), passes_.end(),
                  [](const Found& f) { return f.pass != Pass::kMean; })) {
    if (average_frames_ > 0 && !moved && ++own_frames_ < params_.low_contrast_frames) {
      add_to_mean(image);
    } else {
      average_frames_ = 0;
    }
  } else {
    own_frames_ = 0;
  }
  tracks_ = detections_;
  track_passes_ = passes_;
  return detections_;
}

}  // namespace caves_vision
