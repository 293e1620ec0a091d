// The black square's edges fitted on the linear image (edge_fit.hpp).
#include "caves_vision/edge_fit.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "caves_vision/bilinear.hpp"

namespace caves_vision {
namespace {

constexpr double kReachCells = 0.5;   // the centroid is taken within this of the found edge
constexpr double kStepPx = 0.5;       // along the normal
constexpr double kBaselinePx = 1.0;   // the gradient: grey at +1 px minus grey at -1 px
constexpr int kMinPoints = 8;         // per edge
// The farthest a corner may move: each round's reach is centred on the last round's edges, so
// three rounds (the default) follow an edge up to 1.5 cells, and a corner where two such edges
// meet at a right angle moves about 2 cells (more rounds could follow it further: the limit
// holds them). A limit of one cell refused fits that were bringing back a corner libapriltag had
// put out into the white margin, and tracking by the code then kept that corner in every later
// frame (at_fitted_edges keeps the code's place when the fit is refused).
constexpr double kMaxMoveCells = 2.0;
constexpr double kSettledPx = 0.05;   // no further round once no corner moves more than this
constexpr double kMaxClearFraction = 0.3;  // of an edge left out at each corner, at most

struct Line {
  double px, py, dx, dy;  // a point and a unit direction
};

// One round: each edge's points within kReachCells of a cell across it (the black square's
// extent along the edge's normal, from its middle to the opposite edge's, over cells_across: a
// foreshortened tag's cells are shorter across its long edges), and the lines' crossings.
bool fit_once(const cv::Mat& linear, int cells_across, std::array<double, 8>& corners) {
  double cx = 0.0, cy = 0.0;
  for (int k = 0; k < 4; ++k) cx += corners[2 * k] / 4.0, cy += corners[2 * k + 1] / 4.0;
  const int baseline = static_cast<int>(std::lround(kBaselinePx / kStepPx));
  const float* grey = linear.ptr<float>();
  const int cols = linear.cols, rows = linear.rows;
  const size_t stride = linear.step1();
  std::vector<double> profile;
  std::vector<char> valid;
  std::array<Line, 4> lines;
  for (int k = 0; k < 4; ++k) {
    const int n = (k + 1) % 4, o = (k + 2) % 4, on = (k + 3) % 4;
    const double ax = corners[2 * k], ay = corners[2 * k + 1];
    const double ex = corners[2 * n] - ax, ey = corners[2 * n + 1] - ay;
    const double length = std::hypot(ex, ey);
    if (!(length > 0.0)) return false;
    double nx = ey / length, ny = -ex / length;  // the outward normal
    if (nx * (ax + ex / 2.0 - cx) + ny * (ay + ey / 2.0 - cy) < 0.0) nx = -nx, ny = -ny;
    const double across = nx * (ax + ex / 2.0 - (corners[2 * o] + corners[2 * on]) / 2.0) +
                          ny * (ay + ey / 2.0 - (corners[2 * o + 1] + corners[2 * on + 1]) / 2.0);
    if (!(across > 0.0)) return false;
    const double reach = kReachCells * across / cells_across;
    profile.resize(static_cast<size_t>(std::floor(2.0 * reach / kStepPx)) + 1 + 2 * baseline);
    valid.resize(profile.size());
    // Near a corner the other edge comes within a profile's half-length (reach + baseline) of
    // the point: at a distance t from the corner along this edge it is t sin(angle) away, and
    // the blur spreads its gradient that far in any direction. Points there are left out (an
    // acute corner of 30 degrees: two half-lengths; a right angle: one).
    auto clear_of = [&](int corner, int other) {
      const double ox = corners[2 * other] - corners[2 * corner],
                   oy = corners[2 * other + 1] - corners[2 * corner + 1];
      const double sine = std::abs(ex * oy - ey * ox) / (length * std::hypot(ox, oy));
      return sine > 0.0 ? std::min(kMaxClearFraction, (reach + kBaselinePx) / sine / length)
                        : kMaxClearFraction;
    };
    const double f0 = clear_of(k, on), f1 = 1.0 - clear_of(n, o);
    const int samples = std::max(16, static_cast<int>((f1 - f0) * length / 2.0));
    // points on the edge, then the least-squares line through them (their scatter's main axis)
    double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
    int points = 0;
    for (int s = 0; s < samples; ++s) {
      const double f = f0 + (f1 - f0) * (s + 0.5) / samples;
      const double x0 = ax + f * ex, y0 = ay + f * ey;
      // the grey along the normal from -reach - baseline to reach + baseline, once; the gradient
      // at step i is profile[i + 2 baseline] - profile[i]
      // a profile with both ends inside the image is inside all along (rounding is monotone)
      const int last = static_cast<int>(profile.size()) - 1;
      const double u0 = -reach - kBaselinePx, u1 = u0 + last * kStepPx;
      const bool inside = within(cols, rows, x0 + u0 * nx, y0 + u0 * ny) &&
                          within(cols, rows, x0 + u1 * nx, y0 + u1 * ny);
      for (int j = 0; j <= last; ++j) {
        const double u = -reach - kBaselinePx + j * kStepPx;
        if (inside) {
          profile[j] = bilinear_inside(grey, cols, rows, stride, x0 + u * nx, y0 + u * ny);
          valid[j] = 1;
        } else {
          valid[j] = bilinear(grey, cols, rows, stride, x0 + u * nx, y0 + u * ny, profile[j]);
        }
      }
      double weight = 0.0, moment = 0.0;
      for (int i = 0; i + 2 * baseline < static_cast<int>(profile.size()); ++i) {
        if (!valid[i] || !valid[i + 2 * baseline]) continue;
        const double g = profile[i + 2 * baseline] - profile[i];
        if (g <= 0.0) continue;
        weight += g * g;
        moment += g * g * (-reach + i * kStepPx);
      }
      if (!(weight > 0.0)) continue;
      const double t = moment / weight;
      const double x = x0 + t * nx, y = y0 + t * ny;
      sx += x, sy += y, sxx += x * x, sxy += x * y, syy += y * y;
      ++points;
    }
    if (points < kMinPoints) return false;
    const double mx = sx / points, my = sy / points;
    const double vxx = sxx / points - mx * mx, vxy = sxy / points - mx * my,
                 vyy = syy / points - my * my;
    const double angle = 0.5 * std::atan2(2.0 * vxy, vxx - vyy);
    lines[k] = {mx, my, std::cos(angle), std::sin(angle)};
  }
  // corner k lies on edges k - 1 and k
  std::array<double, 8> fitted;
  for (int k = 0; k < 4; ++k) {
    const Line& p = lines[(k + 3) % 4];
    const Line& q = lines[k];
    const double det = p.dx * -q.dy - -q.dx * p.dy;
    if (std::abs(det) < 1e-6) return false;
    const double bx = q.px - p.px, by = q.py - p.py;
    const double u = (bx * -q.dy - -q.dx * by) / det;
    fitted[2 * k] = p.px + u * p.dx;
    fitted[2 * k + 1] = p.py + u * p.dy;
  }
  corners = fitted;
  return true;
}

}  // namespace

bool fit_edges(const cv::Mat& linear, int cells_across, std::array<double, 8>& corners,
               int max_rounds) {
  if (linear.type() != CV_32F || linear.cols < 2 || linear.rows < 2 || cells_across < 1) {
    return false;
  }
  double side = 0.0;
  for (int k = 0; k < 4; ++k) {
    const int n = (k + 1) % 4;
    side += std::hypot(corners[2 * n] - corners[2 * k], corners[2 * n + 1] - corners[2 * k + 1]);
  }
  const double cell = side / 4.0 / cells_across;
  // The centroid is the edge's only in a reach centred on it (a reach off centre cuts one tail
  // of the gradient's profile and pulls the centroid towards its own middle): each round is
  // centred on the last one's edges.
  std::array<double, 8> fitted = corners;
  for (int round = 0; round < max_rounds; ++round) {
    const std::array<double, 8> last = fitted;
    if (!fit_once(linear, cells_across, fitted)) return false;
    double moved = 0.0, from_start = 0.0;
    for (int k = 0; k < 4; ++k) {
      moved = std::max(moved, std::hypot(fitted[2 * k] - last[2 * k],
                                         fitted[2 * k + 1] - last[2 * k + 1]));
      from_start = std::max(from_start, std::hypot(fitted[2 * k] - corners[2 * k],
                                                   fitted[2 * k + 1] - corners[2 * k + 1]));
    }
    if (!(from_start <= kMaxMoveCells * cell)) return false;
    if (moved <= kSettledPx) break;
  }
  corners = fitted;
  return true;
}

}  // namespace caves_vision
