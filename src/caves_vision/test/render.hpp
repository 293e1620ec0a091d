// Test images: libapriltag's own tag bitmaps (apriltag_to_image) drawn at known corners.
#pragma once

#include <array>
#include <cstdlib>
#include <string>

#include <opencv2/imgproc.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include "caves_vision/tag_detector_core.hpp"

namespace caves_test {

using caves_vision::Point;
using Quad = std::array<Point, 4>;  // a, b, c, d

// Square tag of black-square edge `side` px centred at (cx, cy), turned by yaw about the optical
// axis (clockwise on the screen for yaw > 0), in pixel-centre coordinates.
inline Quad square(double cx, double cy, double side, double yaw = 0.0) {
  const double c = std::cos(yaw), s = std::sin(yaw), h = side / 2.0;
  const double xs[4] = {-h, h, h, -h}, ys[4] = {-h, -h, h, h};
  Quad q;
  for (int k = 0; k < 4; ++k) q[k] = {cx + c * xs[k] - s * ys[k], cy + s * xs[k] + c * ys[k]};
  return q;
}

// Draws tag36h11 `id` (with its white border) so that its black square's corners land on `quad`,
// antialiased by 4x supersampling, over a background of grey level `background`.
inline void draw_tag(cv::Mat& image, int id, const Quad& quad) {
  apriltag_family_t* family = tag36h11_create();
  image_u8_t* bitmap = apriltag_to_image(family, id);
  const int n = bitmap->width;
  const double border = (family->total_width - family->width_at_border) / 2.0;
  cv::Mat tag(n, n, CV_8UC1);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) tag.at<uint8_t>(y, x) = bitmap->buf[y * bitmap->stride + x];
  std::free(bitmap->buf);  // libapriltag 3.3 exports no image_u8_destroy: plain calloc memory
  std::free(bitmap);
  tag36h11_destroy(family);

  constexpr int k = 4;
  // Bitmap pixel-centre coordinates of the black square's corners a, b, c, d.
  const double lo = border - 0.5, hi = n - border - 0.5;
  const cv::Point2f src[4] = {{float(lo), float(lo)}, {float(hi), float(lo)},
                              {float(hi), float(hi)}, {float(lo), float(hi)}};
  cv::Point2f dst[4];
  for (int i = 0; i < 4; ++i)
    dst[i] = {float((quad[i].x + 0.5) * k - 0.5), float((quad[i].y + 0.5) * k - 0.5)};
  cv::Mat big;
  cv::resize(image, big, image.size() * k, 0, 0, cv::INTER_NEAREST);
  cv::warpPerspective(tag, big, cv::getPerspectiveTransform(src, dst), big.size(),
                      cv::INTER_NEAREST, cv::BORDER_TRANSPARENT);
  cv::resize(big, image, image.size(), 0, 0, cv::INTER_AREA);
}

inline cv::Mat blank(uint8_t background = 128, int width = 640, int height = 480) {
  return cv::Mat(height, width, CV_8UC1, cv::Scalar(background));
}

// Contrast loss towards `grey` (0 = none, 1 = flat), as turbid water does.
inline void reduce_contrast(cv::Mat& image, double loss, double grey = 128.0) {
  image.convertTo(image, CV_8UC1, 1.0 - loss, loss * grey);
}

inline void add_noise(cv::Mat& image, double sigma, int seed) {
  cv::Mat noise(image.size(), CV_16SC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat wide;
  image.convertTo(wide, CV_16SC1);
  wide += noise;
  wide.convertTo(image, CV_8UC1);
}

// The quad's corners as x y pairs (the code check's and the edge fit's form).
inline std::array<double, 8> flat(const Quad& q) {
  std::array<double, 8> out;
  for (int k = 0; k < 4; ++k) out[2 * k] = q[k].x, out[2 * k + 1] = q[k].y;
  return out;
}

inline caves_vision::GrayView view(const cv::Mat& m) {
  return {m.data, m.cols, m.rows, static_cast<int>(m.step)};
}

}  // namespace caves_test
