// The detector's low-contrast stage (docs/vision.md, "Murky water"): a region smoothed against
// sensor noise and stretched between its black and white, so that libapriltag's grey-level
// thresholds (min_white_black_diff, the decision margin) count in parts of the tag's contrast
// rather than in grey levels, and a backlit tag's white border reads white.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace caves_vision {

// Standard deviation of the sensor noise in a region, from the median absolute difference of
// horizontal neighbours on every other row (robust to edges; MAD / (0.6745 sqrt 2)).
double noise_sigma(const uint8_t* data, int width, int height, int stride);

struct ContrastStage {
  double smoothing_px = 1.5;  // Gaussian sigma against noise (a quarter of a bit cell or less)
  double scale_px = 24.0;     // radius of the local black and white (about two bit cells)
  double noise_sigmas = 4.0;  // contrast below this many (smoothed) noise sigmas is not amplified
  double compress = 3.0;      // k of log(1 + k x) / log(1 + k)
};

// s = the region smoothed; lo, hi = its local black and white (minimum and maximum within
// scale_px, smoothed); span = max(hi - lo, noise_sigmas x the noise left after the smoothing,
// sigma / (2 sqrt(pi) smoothing_px)); x = clamp((s - lo) / span, 0, 1) and
// out = 255 log(1 + k x) / log(1 + k): a grey 1 / (1 + sqrt(1 + k)) of the way from black to the
// local white reads half way (a third for k = 3, a fifth for k = 15), so the white border of a
// tag backlit by a background up to 3 (5) times brighter above black still reads white; the
// noise near black is amplified k / log(1 + k) times (2.2, 5.5). `out`: width x height, dense.
class ContrastNormaliser {
 public:
  // `region`: CV_8U or CV_32F; `noise`: its noise sigma before the smoothing (noise_sigma()).
  void run(const cv::Mat& region, double noise, const ContrastStage& stage,
           std::vector<uint8_t>& out);
  // The last region run, smoothed and not yet stretched (CV_32F): linear in the grey.
  const cv::Mat& smoothed() const { return smooth_; }

 private:
  static constexpr int kLutSize = 1024;
  cv::Mat smooth_, small_, lo_, hi_, up_lo_, up_hi_;
  uint8_t lut_[kLutSize] = {};
  double lut_compress_ = -1.0;
};

}  // namespace caves_vision
