// Bilinear interpolation of a grey image, shared by the code check and the edge fit.
#pragma once

#include <algorithm>
#include <cstddef>

namespace caves_vision {

// The grey at (x, y) in pixel-centre coordinates of a width x height image of T (uint8_t or
// float) with `stride` elements from one row to the next, unchecked: the image at least 2 pixels
// a side and (x, y) inside it. Inlined: the edge fit's and code check's inner loops call it.
template <typename T>
[[gnu::always_inline]] inline double bilinear_inside(const T* data, int width, int height,
                                                    size_t stride, double x, double y) {
  const int x0 = std::min(static_cast<int>(x), width - 2);
  const int y0 = std::min(static_cast<int>(y), height - 2);
  const double fx = x - x0, fy = y - y0;
  const T* r0 = data + static_cast<size_t>(y0) * stride + x0;
  const T* r1 = r0 + stride;
  return (1.0 - fy) * ((1.0 - fx) * r0[0] + fx * r0[1]) + fy * ((1.0 - fx) * r1[0] + fx * r1[1]);
}

// Whether (x, y), in pixel-centre coordinates, lies within a width x height image's pixel centres.
inline bool within(int width, int height, double x, double y) {
  return x >= 0.0 && y >= 0.0 && x <= width - 1.0 && y <= height - 1.0;
}

// The same, checked: false outside the image (or for an image less than 2 pixels a side).
template <typename T>
bool bilinear(const T* data, int width, int height, size_t stride, double x, double y,
              double& out) {
  if (width < 2 || height < 2) return false;
  if (!within(width, height, x, y)) return false;
  out = bilinear_inside(data, width, height, stride, x, y);
  return true;
}

}  // namespace caves_vision
