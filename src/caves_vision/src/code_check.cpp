// Tracking by the code (code_check.hpp).
#include "caves_vision/code_check.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "caves_vision/bilinear.hpp"

namespace caves_vision {
namespace {

constexpr int kSamples = 4;          // per cell and axis: the middles of its quarters
constexpr double kNoiseFloor = 0.25; // grey levels: below, the 8-bit input is the limit

// Least-squares plane v = p0 + p1 x + p2 y through (x, y, v) triples.
std::array<double, 3> plane(const std::vector<std::array<double, 3>>& points) {
  cv::Matx33d a = cv::Matx33d::zeros();
  cv::Vec3d b(0.0, 0.0, 0.0);
  for (const auto& p : points) {
    const cv::Vec3d row(1.0, p[0], p[1]);
    a += row * row.t();
    b += row * p[2];
  }
  cv::Vec3d x;
  if (!cv::solve(a, b, x, cv::DECOMP_CHOLESKY)) return {0.0, 0.0, 0.0};
  return {x[0], x[1], x[2]};
}

double at_plane(const std::array<double, 3>& p, double x, double y) {
  return p[0] + p[1] * x + p[2] * y;
}

}  // namespace

CodeCheck::CodeCheck(std::vector<uint8_t> bitmap, int total, int border)
    : bitmap_(std::move(bitmap)), total_(total), border_(border) {}

bool CodeCheck::sample(const uint8_t* data, int width, int height, int stride,
                       const std::array<double, 8>& corners, std::vector<double>& means) const {
  const float lo = static_cast<float>(border_), hi = static_cast<float>(total_ - border_);
  std::vector<cv::Point2f> image;
  for (int k = 0; k < 4; ++k) {
    image.emplace_back(static_cast<float>(corners[2 * k]), static_cast<float>(corners[2 * k + 1]));
  }
  // cell coordinates (cell i spans [i, i + 1)) -> pixel-centre coordinates
  const cv::Matx33d h(cv::getPerspectiveTransform(
      std::vector<cv::Point2f>{{lo, lo}, {hi, lo}, {hi, hi}, {lo, hi}}, image));
  means.assign(static_cast<size_t>(total_) * total_, 0.0);
  for (int j = 0; j < total_; ++j) {
    for (int i = 0; i < total_; ++i) {
      double sum = 0.0;
      for (int sj = 0; sj < kSamples; ++sj) {
        for (int si = 0; si < kSamples; ++si) {
          const double u = i + (si + 0.5) / kSamples, v = j + (sj + 0.5) / kSamples;
          const double w = h(2, 0) * u + h(2, 1) * v + h(2, 2);
          double grey = 0.0;
          if (!(w > 0.0) || !bilinear(data, width, height, static_cast<size_t>(stride),
                                      (h(0, 0) * u + h(0, 1) * v + h(0, 2)) / w,
                                      (h(1, 0) * u + h(1, 1) * v + h(1, 2)) / w, grey)) {
            return false;  // part of the tag is outside the image
          }
          sum += grey;
        }
      }
      means[static_cast<size_t>(j) * total_ + i] = sum / (kSamples * kSamples);
    }
  }
  return true;
}

CodeMatch CodeCheck::judge(const std::vector<double>& means, const std::array<double, 8>& corners,
                           int max_hamming, double min_sigmas) const {
  CodeMatch match;
  // black: the black border and the cells the code says are black; white: the cells it says
  // are white (not the white margin: a bright surround's halo lightens it); a plane each
  std::vector<std::array<double, 3>> white, black;
  for (int j = border_; j < total_ - border_; ++j) {
    for (int i = border_; i < total_ - border_; ++i) {
      const size_t k = static_cast<size_t>(j) * total_ + i;
      const std::array<double, 3> cell{i + 0.5, j + 0.5, means[k]};
      if (bitmap_[k]) {
        white.push_back(cell);
      } else {
        black.push_back(cell);
      }
    }
  }
  if (white.size() < 3 || black.size() < 3) return match;
  const auto pw = plane(white), pb = plane(black);
  std::vector<double> residuals(white.size() + black.size());
  auto residual = [](const std::array<double, 3>& plane_fit) {
    return [&plane_fit](const std::array<double, 3>& p) {
      return std::abs(p[2] - at_plane(plane_fit, p[0], p[1]));
    };
  };
  std::transform(white.begin(), white.end(), residuals.begin(), residual(pw));
  std::transform(black.begin(), black.end(), residuals.begin() + white.size(), residual(pb));
  std::nth_element(residuals.begin(), residuals.begin() + residuals.size() / 2, residuals.end());
  const double sigma = std::max(kNoiseFloor, residuals[residuals.size() / 2] / 0.6745);
  const double centre = total_ / 2.0;
  const double contrast = at_plane(pw, centre, centre) - at_plane(pb, centre, centre);
  match.noise = sigma;
  match.sigmas = contrast / sigma;
  if (match.sigmas < min_sigmas) return match;
  // the data cells, thresholded half way between the planes
  int errors = 0, cells = 0;
  double margin = 0.0;
  for (int j = border_ + 1; j < total_ - border_ - 1; ++j) {
    for (int i = border_ + 1; i < total_ - border_ - 1; ++i) {
      const double x = i + 0.5, y = j + 0.5;
      const double threshold = (at_plane(pw, x, y) + at_plane(pb, x, y)) / 2.0;
      const double d = means[static_cast<size_t>(j) * total_ + i] - threshold;
      const bool expected = bitmap_[static_cast<size_t>(j) * total_ + i] != 0;
      errors += (d > 0.0) != expected;
      margin += expected ? d : -d;
      ++cells;
    }
  }
  match.hamming = errors;
  match.margin = cells > 0 ? margin / cells : 0.0;
  match.found = errors <= max_hamming && match.margin > 0.0;
  match.corners = corners;
  return match;
}

CodeMatch CodeCheck::at(const uint8_t* data, int width, int height, int stride,
                        const std::array<double, 8>& corners, int max_hamming,
                        double min_sigmas) const {
  std::vector<double> means;
  if (!sample(data, width, height, stride, corners, means)) return CodeMatch{};
  return judge(means, corners, max_hamming, min_sigmas);
}

CodeMatch CodeCheck::orient(const uint8_t* data, int width, int height, int stride,
                            const std::array<double, 8>& corners, int max_hamming,
                            double min_sigmas) const {
  std::vector<double> means, turned(static_cast<size_t>(total_) * total_);
  if (!sample(data, width, height, stride, corners, means)) return CodeMatch{};
  // Corner k of an order is corner o(k) of the given one: o(k) = r + k or r - k (mod 4). The
  // order's cell (i, j) is then the given order's cell A(i, j), A the symmetry of the bitmap's
  // square taking its corner k to its corner o(k); the samples of a cell are symmetric within
  // it, so its mean is the same.
  const double lo = border_, hi = total_ - border_;
  const std::array<cv::Point2f, 4> square{cv::Point2f(lo, lo), cv::Point2f(hi, lo),
                                          cv::Point2f(hi, hi), cv::Point2f(lo, hi)};
  CodeMatch best;
  bool any = false;
  for (int mirrored = 0; mirrored < 2; ++mirrored) {
    for (int r = 0; r < 4; ++r) {
      std::array<int, 4> o;
      for (int k = 0; k < 4; ++k) o[k] = mirrored ? (r - k + 4) % 4 : (r + k) % 4;
      const cv::Point2f from[3] = {square[0], square[1], square[3]};
      const cv::Point2f to[3] = {square[o[0]], square[o[1]], square[o[3]]};
      const cv::Matx23d a(cv::getAffineTransform(from, to));
      for (int j = 0; j < total_; ++j) {
        for (int i = 0; i < total_; ++i) {
          const double x = a(0, 0) * (i + 0.5) + a(0, 1) * (j + 0.5) + a(0, 2);
          const double y = a(1, 0) * (i + 0.5) + a(1, 1) * (j + 0.5) + a(1, 2);
          turned[static_cast<size_t>(j) * total_ + i] =
              means[static_cast<size_t>(std::floor(y)) * total_ +
                    static_cast<size_t>(std::floor(x))];
        }
      }
      std::array<double, 8> ordered;
      for (int k = 0; k < 4; ++k) {
        ordered[2 * k] = corners[2 * o[k]];
        ordered[2 * k + 1] = corners[2 * o[k] + 1];
      }
      const CodeMatch m = judge(turned, ordered, max_hamming, min_sigmas);
      if (m.sigmas >= min_sigmas && m.margin > 0.0 &&
          (!any || m.hamming < best.hamming ||
           (m.hamming == best.hamming && m.margin > best.margin))) {
        best = m;
        any = true;
      }
    }
  }
  return best;
}

CodeMatch CodeCheck::find(const uint8_t* data, int width, int height, int stride,
                          const std::array<double, 8>& corners, int max_hamming,
                          double min_sigmas) const {
  // a cell: the black square's mean side over its cells
  double side = 0.0;
  for (int k = 0; k < 4; ++k) {
    const int n = (k + 1) % 4;
    side += std::hypot(corners[2 * n] - corners[2 * k], corners[2 * n + 1] - corners[2 * k + 1]);
  }
  const double cell = side / 4.0 / (total_ - 2 * border_);
  auto shifted = [&](double dx, double dy) {
    std::array<double, 8> c = corners;
    for (int k = 0; k < 4; ++k) c[2 * k] += dx, c[2 * k + 1] += dy;
    return c;
  };
  // the best of the shifts: fewest bit errors, then a margin larger beyond its noise
  const int data_cells = (total_ - 2 * border_ - 2) * (total_ - 2 * border_ - 2);
  auto better = [&](const CodeMatch& a, const CodeMatch& b) {
    if (a.found != b.found) return a.found;
    if (a.hamming != b.hamming) return a.hamming < b.hamming;
    return a.margin > b.margin + 2.0 * b.noise / std::sqrt(std::max(1, data_cells));
  };
  CodeMatch best = at(data, width, height, stride, corners, max_hamming, min_sigmas);
  double bx = 0.0, by = 0.0;
  for (const double step : {cell / 4.0, cell / 8.0, cell / 16.0}) {
    const double cx = bx, cy = by;
    for (int j = -1; j <= 1; ++j) {
      for (int i = -1; i <= 1; ++i) {
        if (i == 0 && j == 0) continue;
        const CodeMatch m = at(data, width, height, stride,
                               shifted(cx + i * step, cy + j * step), max_hamming, min_sigmas);
        if (better(m, best)) best = m, bx = cx + i * step, by = cy + j * step;
      }
    }
  }
  return best;
}

}  // namespace caves_vision
