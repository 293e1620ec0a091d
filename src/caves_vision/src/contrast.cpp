// Contrast stretch for murky water (contrast.hpp).
#include "caves_vision/contrast.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

#include <opencv2/imgproc.hpp>

namespace caves_vision {
namespace {

// The local black and white are smooth: computed at 1/kStatScale resolution.
constexpr int kStatScale = 4;

}  // namespace

double noise_sigma(const uint8_t* data, int width, int height, int stride) {
  std::array<int, 256> histogram{};
  int count = 0;
  for (int y = 0; y < height; y += 2) {
    const uint8_t* row = data + static_cast<size_t>(y) * stride;
    for (int x = 1; x < width; ++x) {
      histogram[std::abs(static_cast<int>(row[x]) - static_cast<int>(row[x - 1]))]++;
      ++count;
    }
  }
  if (count == 0) return 0.0;
  int seen = 0, median = 0;
  while (median < 255 && (seen += histogram[median]) * 2 < count) ++median;
  return static_cast<double>(median) / (0.6745 * std::sqrt(2.0));
}

void ContrastNormaliser::run(const cv::Mat& src, double noise, const ContrastStage& stage,
                             std::vector<uint8_t>& out) {
  const int width = src.cols, height = src.rows;
  src.convertTo(smooth_, CV_32F);
  double left = noise;
  if (stage.smoothing_px > 0.0) {
    cv::GaussianBlur(smooth_, smooth_, cv::Size(), stage.smoothing_px, 0.0, cv::BORDER_REPLICATE);
    left /= 2.0 * std::sqrt(M_PI) * stage.smoothing_px;
  }
  // Below a quarter grey level the 8-bit input itself is the limit.
  const float floor = static_cast<float>(stage.noise_sigmas * std::max(0.25, left));
  out.resize(static_cast<size_t>(width) * height);
  const cv::Size small(std::max(1, width / kStatScale), std::max(1, height / kStatScale));
  cv::resize(smooth_, small_, small, 0.0, 0.0, cv::INTER_AREA);
  const int r = std::max(1, static_cast<int>(std::ceil(stage.scale_px / kStatScale)));
  const cv::Mat kernel = cv::Mat::ones(2 * r + 1, 2 * r + 1, CV_8U);
  cv::erode(small_, lo_, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::dilate(small_, hi_, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::GaussianBlur(lo_, lo_, cv::Size(), r / 2.0, 0.0, cv::BORDER_REPLICATE);
  cv::GaussianBlur(hi_, hi_, cv::Size(), r / 2.0, 0.0, cv::BORDER_REPLICATE);
  cv::resize(lo_, up_lo_, src.size(), 0.0, 0.0, cv::INTER_LINEAR);
  cv::resize(hi_, up_hi_, src.size(), 0.0, 0.0, cv::INTER_LINEAR);
  if (stage.compress != lut_compress_) {   // 255 log(1 + k x) / log(1 + k) on kLutSize steps
    const double k = stage.compress;
    for (int i = 0; i < kLutSize; ++i) {
      lut_[i] = static_cast<uint8_t>(255.0 * std::log1p(k * i / (kLutSize - 1.0)) / std::log1p(k)
                                     + 0.5);
    }
    lut_compress_ = stage.compress;
  }
  const float steps = kLutSize - 1.0f;
  for (int y = 0; y < height; ++y) {
    const float* v = smooth_.ptr<float>(y);
    const float* lo = up_lo_.ptr<float>(y);
    const float* hi = up_hi_.ptr<float>(y);
    uint8_t* o = out.data() + static_cast<size_t>(y) * width;
    for (int x = 0; x < width; ++x) {
      const float t = std::clamp((v[x] - lo[x]) / std::max(hi[x] - lo[x], floor), 0.0f, 1.0f);
      o[x] = lut_[static_cast<int>(t * steps + 0.5f)];
    }
  }
}

}  // namespace caves_vision
