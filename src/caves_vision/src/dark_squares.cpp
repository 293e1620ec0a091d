// Candidate black squares for acquisition by the code (dark_squares.hpp).
#include "caves_vision/dark_squares.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace caves_vision {
namespace {

// The smoothings: the frame's, and twice it for large tags (white noise falls as 1 / sigma;
// a quarter of a cell at 2 sigma still keeps a 24 px tag's cells apart).
constexpr double kSmoothings[] = {1.0, 2.0};
// The local mean's box sides, px: about twice the side of tags 20-50 px and 50-120 px wide, so
// that the box holds the black square, its white margin and some surround.
constexpr int kBoxesPx[] = {41, 101};
// A pixel is dark if it lies this many smoothed-noise sigmas under the local mean: a loose cut
// (the code decides), above what the noise alone crosses in most of a blob.
constexpr double kDarkSigmas = 1.5;
// The smallest black square: 17 px across (8 cells of 2 px, the least that the code check's
// 4x4 samples per cell resolve); the largest: 0.3 of the frame.
constexpr double kMinAreaPx = 300.0;
constexpr double kMaxAreaShare = 0.3;
// The hull is a quadrilateral within this share of its perimeter (a tag seen in perspective is
// one; a blob of noise rarely is).
constexpr double kPolygonTolerance = 0.05;
constexpr double kSamePx = 2.0;

// Whether every corner of a lies within kSamePx of b's (squared: the corners are whole pixels).
bool same_place(const std::array<double, 8>& a, const std::array<double, 8>& b) {
  for (int k = 0; k < 4; ++k) {
    const double dx = a[2 * k] - b[2 * k], dy = a[2 * k + 1] - b[2 * k + 1];
    if (dx * dx + dy * dy >= kSamePx * kSamePx) return false;
  }
  return true;
}

}  // namespace

std::vector<std::array<double, 8>> dark_squares(const cv::Mat& smoothed, double smoothing_px,
                                                double noise) {
  std::vector<std::array<double, 8>> out;
  const double max_area = kMaxAreaShare * static_cast<double>(smoothed.total());
  cv::Mat s, mean, dark;
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Point> hull, polygon;
  // the blobs of a mask whose hull is a quadrilateral, each place once
  auto add_quadrilaterals = [&](const cv::Mat& mask) {
    cv::findContours(mask, contours, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
    for (const auto& contour : contours) {
      const double area = cv::contourArea(contour);
      if (area < kMinAreaPx || area > max_area) continue;
      cv::convexHull(contour, hull);
      cv::approxPolyDP(hull, polygon, kPolygonTolerance * cv::arcLength(hull, true), true);
      if (polygon.size() != 4) continue;
      std::array<double, 8> q;
      for (int k = 0; k < 4; ++k) {
        q[2 * k] = polygon[k].x;
        q[2 * k + 1] = polygon[k].y;
      }
      if (std::none_of(out.begin(), out.end(),
                       [&](const std::array<double, 8>& o) { return same_place(o, q); })) {
        out.push_back(q);
      }
    }
  };
  for (const double factor : kSmoothings) {
    const double sigma = std::max(0.5, smoothing_px) * factor;
    if (factor == 1.0) {
      s = smoothed;
    } else {
      // on top of smoothing_px: the variances add
      cv::GaussianBlur(smoothed, s, cv::Size(), sigma * std::sqrt(1.0 - 1.0 / (factor * factor)));
    }
    // white noise of sigma n smoothed by a Gaussian of sigma s: n / (2 sqrt(pi) s)
    const double cut = kDarkSigmas * noise / (2.0 * std::sqrt(M_PI) * sigma);
    // The smoothed noise's own dark blobs are about 2 sigma across; one that touches the black
    // square joins it, and their hull is no longer a quadrilateral. Opened by a disk that wide
    // (odd), the mask loses every part narrower than the disk, such blobs and the necks that
    // join them, while a black square keeps its shape with its corners rounded (the edge fit
    // finds them again). A small tag's border a cell wide can be narrower than the disk: the
    // mask is searched both as it is and opened.
    const int width = 2 * static_cast<int>(std::lround(sigma)) + 1;
    const cv::Mat disk = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(width, width));
    for (const int box : kBoxesPx) {
      cv::blur(s, mean, cv::Size(box, box));
      cv::compare(s, mean - cut, dark, cv::CMP_LT);
      add_quadrilaterals(dark);
      cv::morphologyEx(dark, dark, cv::MORPH_OPEN, disk);
      add_quadrilaterals(dark);
    }
  }
  return out;
}

}  // namespace caves_vision
