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

// The base's polynomial terms in (u, v), degree 0..3 in order: 1; u, v; u^2, uv, v^2; u^3 ...
constexpr int kTermsOfDegree[] = {1, 3, 6, 10};
constexpr int kContrastTerms = 3;  // the contrast: a plane

// Terms of degree <= `degree` at (u, v), written to `row`.
void polynomial(double u, double v, int degree, double* row) {
  int n = 0;
  for (int d = 0; d <= degree; ++d) {
    for (int k = 0; k <= d; ++k) row[n++] = std::pow(u, d - k) * std::pow(v, k);
  }
}

}  // namespace

CodeCheck::CodeCheck(std::vector<uint8_t> bitmap, int total, int border)
    : bitmap_(std::move(bitmap)), total_(total), border_(border) {
  // Corner k of order n is corner o(k) of the given one: o(k) = r + k or r - k (mod 4), n = 4
  // mirrored + r. The order's cell (i, j) is then the given order's cell A(i, j), A the symmetry
  // of the bitmap's square taking its corner k to its corner o(k); the samples of a cell are
  // symmetric within it, so its mean is the same (orders()).
  const double lo = border_, hi = total_ - border_;
  const std::array<cv::Point2f, 4> square{cv::Point2f(lo, lo), cv::Point2f(hi, lo),
                                          cv::Point2f(hi, hi), cv::Point2f(lo, hi)};
  for (int mirrored = 0; mirrored < 2; ++mirrored) {
    for (int r = 0; r < 4; ++r) {
      const size_t n = static_cast<size_t>(4 * mirrored + r);
      std::array<int, 4>& o = order_corners_[n];
      for (int k = 0; k < 4; ++k) o[k] = mirrored ? (r - k + 4) % 4 : (r + k) % 4;
      const cv::Point2f from[3] = {square[0], square[1], square[3]};
      const cv::Point2f to[3] = {square[o[0]], square[o[1]], square[o[3]]};
      const cv::Matx23d a(cv::getAffineTransform(from, to));
      std::vector<int>& cells = order_cells_[n];
      cells.resize(static_cast<size_t>(total_) * total_);
      for (int j = 0; j < total_; ++j) {
        for (int i = 0; i < total_; ++i) {
          const double x = a(0, 0) * (i + 0.5) + a(0, 1) * (j + 0.5) + a(0, 2);
          const double y = a(1, 0) * (i + 0.5) + a(1, 1) * (j + 0.5) + a(1, 2);
          cells[static_cast<size_t>(j) * total_ + i] =
              static_cast<int>(std::floor(y)) * total_ + static_cast<int>(std::floor(x));
        }
      }
    }
  }
  // The model of the black square's cells (code_check.hpp): grey = base(u, v) + white (k0 + k1 u
  // + k2 v), (u, v) the cell centre's offset from the tag's centre in half black squares. The
  // base's degree: the highest, up to 3, with at least 4 cells per parameter (tag36h11's 64
  // cells: degree 3, 13 parameters).
  const int side = total_ - 2 * border_;
  cells_ = side > 0 ? side * side : 0;
  degree_ = 3;
  while (degree_ > 0 && 4 * (kTermsOfDegree[degree_] + kContrastTerms) > cells_) --degree_;
  parameters_ = kTermsOfDegree[degree_] + kContrastTerms;
  if (cells_ < 4 * parameters_) return;
  design_ = cv::Mat(cells_, parameters_, CV_64F);
  cut_ = cv::Mat(cells_, parameters_, CV_64F);
  const int b = kTermsOfDegree[degree_];
  for (int j = 0; j < side; ++j) {
    for (int i = 0; i < side; ++i) {
      const int c = j * side + i;
      const double white =
          bitmap_[static_cast<size_t>(j + border_) * total_ + i + border_] != 0 ? 1.0 : 0.0;
      double* row = design_.ptr<double>(c);
      double* cut = cut_.ptr<double>(c);
      const double u = (i + 0.5) / (side / 2.0) - 1.0, v = (j + 0.5) / (side / 2.0) - 1.0;
      polynomial(u, v, degree_, row);
      std::copy(row, row + b, cut);
      row[b] = white, row[b + 1] = white * u, row[b + 2] = white * v;
      cut[b] = 0.5, cut[b + 1] = 0.5 * u, cut[b + 2] = 0.5 * v;  // half way to white
    }
  }
  // least squares: parameters = solve_ means; an id whose labels the model cannot separate (no
  // white cell, say) has none, and is never found
  cv::Mat normal = design_.t() * design_;
  cv::Mat inverse;
  if (cv::invert(normal, inverse, cv::DECOMP_CHOLESKY) == 0.0) {
    design_.release();
    return;
  }
  solve_ = inverse * design_.t();
}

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
  // the black square's cells only: judge() leaves the white margin out of the fit, so a tag whose
  // margin the image's edge cuts off is read too
  means.assign(static_cast<size_t>(total_) * total_, 0.0);
  for (int j = border_; j < total_ - border_; ++j) {
    for (int i = border_; i < total_ - border_; ++i) {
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
                           int max_hamming, double min_sigmas, bool contrast_first) const {
  CodeMatch match;
  if (design_.empty()) return match;
  const int side = total_ - 2 * border_;
  // the black square's cell means, in design_'s order, and the model fitted to them (plain
  // products into buffers kept by the thread: judge runs for every order of every candidate,
  // and cv::Mat's expressions allocated three matrices each time)
  thread_local std::vector<double> y, p, residuals;
  y.resize(static_cast<size_t>(cells_));
  p.assign(static_cast<size_t>(parameters_), 0.0);
  residuals.resize(static_cast<size_t>(cells_));
  for (int j = 0; j < side; ++j) {
    for (int i = 0; i < side; ++i) {
      y[j * side + i] = means[static_cast<size_t>(j + border_) * total_ + i + border_];
    }
  }
  const int white = kTermsOfDegree[degree_];  // the contrast's constant term
  auto fit = [&](int k) {
    const double* row = solve_.ptr<double>(k);
    for (int c = 0; c < cells_; ++c) p[k] += row[c] * y[c];
  };
  // A negative contrast (these labels read the tag's negative) is refused by any min_sigmas >= 0
  // whatever the noise: orient() asks for it first, and judges the rest only where it is not.
  if (contrast_first && min_sigmas >= 0.0) {
    fit(white);
    if (p[white] < 0.0) return match;
    p[white] = 0.0;
  }
  for (int k = 0; k < parameters_; ++k) fit(k);
  // a cell's value under the model's terms `row` (a row of design_ or cut_)
  auto model = [&](const cv::Mat& terms, int c) {
    const double* row = terms.ptr<double>(c);
    double v = 0.0;
    for (int k = 0; k < parameters_; ++k) v += row[k] * p[k];
    return v;
  };
  for (int c = 0; c < cells_; ++c) residuals[c] = std::abs(y[c] - model(design_, c));
  std::nth_element(residuals.begin(), residuals.begin() + cells_ / 2, residuals.end());
  // the median absolute residual of a normal scatter is 0.6745 sigma; the fit's parameters take
  // parameters_ of the cells' degrees of freedom
  const double sigma = std::max(kNoiseFloor, residuals[cells_ / 2] / 0.6745 *
                                                 std::sqrt(static_cast<double>(cells_) /
                                                           (cells_ - parameters_)));
  const double contrast = p[white];  // white - black at the centre
  match.noise = sigma;
  match.sigmas = contrast / sigma;
  if (match.sigmas < min_sigmas) return match;
  // the data cells (inside the black border), cut half way between black and white
  int errors = 0, data = 0;
  double margin = 0.0;
  for (int j = 1; j < side - 1; ++j) {
    for (int i = 1; i < side - 1; ++i) {
      const double d = y[j * side + i] - model(cut_, j * side + i);
      const bool expected = bitmap_[static_cast<size_t>(j + border_) * total_ + i + border_] != 0;
      errors += (d > 0.0) != expected;
      margin += expected ? d : -d;
      ++data;
    }
  }
  match.hamming = errors;
  match.margin = data > 0 ? margin / data : 0.0;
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

bool CodeCheck::orders(const uint8_t* data, int width, int height, int stride,
                       const std::array<double, 8>& corners, Orders& out) const {
  thread_local std::vector<double> means;
  if (!sample(data, width, height, stride, corners, means)) return false;
  for (size_t n = 0; n < out.means.size(); ++n) {
    const std::vector<int>& from = order_cells_[n];
    std::vector<double>& turned = out.means[n];
    turned.resize(from.size());
    for (size_t c = 0; c < from.size(); ++c) turned[c] = means[static_cast<size_t>(from[c])];
    for (int k = 0; k < 4; ++k) {
      out.corners[n][2 * k] = corners[2 * order_corners_[n][k]];
      out.corners[n][2 * k + 1] = corners[2 * order_corners_[n][k] + 1];
    }
  }
  return true;
}

CodeMatch CodeCheck::orient(const Orders& orders, int max_hamming, double min_sigmas) const {
  CodeMatch best;
  bool any = false;
  for (size_t n = 0; n < orders.means.size(); ++n) {
    const CodeMatch m = judge(orders.means[n], orders.corners[n], max_hamming, min_sigmas, true);
    if (m.sigmas >= min_sigmas && m.margin > 0.0 &&
        (!any || m.hamming < best.hamming ||
         (m.hamming == best.hamming && m.margin > best.margin))) {
      best = m;
      any = true;
    }
  }
  return best;
}

CodeMatch CodeCheck::orient(const uint8_t* data, int width, int height, int stride,
                            const std::array<double, 8>& corners, int max_hamming,
                            double min_sigmas) const {
  Orders o;
  if (!orders(data, width, height, stride, corners, o)) return CodeMatch{};
  return orient(o, max_hamming, min_sigmas);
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
