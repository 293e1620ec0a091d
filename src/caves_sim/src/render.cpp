// Render mode's image formation (render.h; the model and its sources: caves_sim/water.py and
// docs/simulation.md). The crop arithmetic follows caves_sim/render.py's description.
#include "caves_sim/render.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace {

constexpr int kBlock = 8;           // JPEG block: a grey JPEG codes every block on its own
constexpr double kHaloCells = 3.0;  // the halo is blurred on cells of at most a third of its sigma
constexpr double kHaloMargin = 2.5; // crop margin in halo standard deviations (the rest < 1 %)
constexpr int kSupersample = 2;     // the tag's coverage: 2x2 samples per pixel

cv::Mat wrap(const float* data, int width, int height) {
  return cv::Mat(height, width, CV_32F, const_cast<float*>(data));
}

// Working images, reused from frame to frame: a fresh allocation of a few hundred kilobytes every
// frame costs page faults. One pool per thread; a slot's image is valid until its next use.
enum Slot {
  kValue, kCover, kFormedTag, kDiff, kSmall, kHaloTag, kFormed, kExponent, kWeights, kSlots
};

cv::Mat scratch(Slot slot, int rows, int cols) {
  thread_local std::vector<float> pool[kSlots];
  std::vector<float>& buffer = pool[slot];
  if (buffer.size() < static_cast<size_t>(rows) * cols) buffer.resize(static_cast<size_t>(rows) * cols);
  return cv::Mat(rows, cols, CV_32F, buffer.data());
}

// [lo, hi) widened to whole JPEG blocks, clipped to [0, size).
void aligned(double lo, double hi, int size, int& a, int& b) {
  a = std::max(0, static_cast<int>(std::floor(lo / kBlock)) * kBlock);
  b = std::min(size, static_cast<int>(std::ceil(hi / kBlock)) * kBlock);
}

// The halo is smooth: it is blurred on s x s cells, s the largest of 8, 4, 2, 1 (whole JPEG
// blocks) that leaves kHaloCells cells per sigma (a linear enlargement is then within 1.5 % of
// the Gaussian's peak: h^2 / 8 of its curvature 1 / sigma^2).
int halo_scale(const caves_formation& f) {
  int s = kBlock;
  while (s > 1 && f.halo_px / s < kHaloCells) s /= 2;
  return s;
}

// G_halo on the cells: the shrinking (a box, variance s^2 / 12 px^2) and the linear enlargement
// (a triangle, s^2 / 6) widen the blur by s^2 / 4 in all: the cells' sigma leaves that out.
void blur_cells(const caves_formation& f, int s, cv::Mat small) {
  const double sigma = std::sqrt(std::max(f.halo_px * f.halo_px - s * s / 4.0, 0.0)) / s;
  if (sigma > 0.0) cv::GaussianBlur(small, small, cv::Size(), sigma, 0.0, cv::BORDER_REPLICATE);
}

// out (source's size, CV_32F) = G_halo * source.
void halo(const caves_formation& f, const cv::Mat& source, cv::Mat out) {
  if (f.halo_px <= 0.0) {
    out.setTo(0.0f);
    return;
  }
  const int s = halo_scale(f);
  cv::Mat small = scratch(kSmall, std::max(1, source.rows / s), std::max(1, source.cols / s));
  cv::resize(source, small, small.size(), 0.0, 0.0, cv::INTER_AREA);
  blur_cells(f, s, small);
  cv::resize(small, out, source.size(), 0.0, 0.0, cv::INTER_LINEAR);
}

// The halo of the tag's difference from the background over `area` (whole halo cells): G_halo *
// source, where source is given over `box` and zero elsewhere (area's coordinates; box of whole
// cells). Equal to halo() of the whole area where it is computed: only box's cells are shrunk
// (a cell's mean depends on that cell alone), and `out` (area's size) is enlarged over `need`
// and wherever the halo reaches half a grey level (a cell of the enlarged halo is a mix of its
// own and its neighbours' blurred values; elsewhere a finished pixel plus the halo rounds to
// itself). Returns that second region.
cv::Rect tag_halo(const caves_formation& f, cv::Size area, const cv::Mat& source, cv::Rect box,
                  cv::Rect need, cv::Mat out) {
  if (f.halo_px <= 0.0) {
    out(need).setTo(0.0f);
    return {};
  }
  const int s = halo_scale(f);
  cv::Mat small = scratch(kSmall, area.height / s, area.width / s);
  small.setTo(0.0f);
  const cv::Rect shrunk(box.x / s, box.y / s, box.width / s, box.height / s);
  cv::resize(source, small(shrunk), shrunk.size(), 0.0, 0.0, cv::INTER_AREA);
  blur_cells(f, s, small);
  int lo_x = small.cols, lo_y = small.rows, hi_x = -1, hi_y = -1;
  for (int y = 0; y < small.rows; ++y) {
    const float* v = small.ptr<float>(y);
    for (int x = 0; x < small.cols; ++x) {
      if (std::abs(v[x]) < 0.5f) continue;
      lo_x = std::min(lo_x, x), hi_x = std::max(hi_x, x);
      lo_y = std::min(lo_y, y), hi_y = std::max(hi_y, y);
    }
  }
  // Regions of cells and one cell more around them (within the area), so that each of their
  // pixels mixes the same neighbours as in the whole area's enlargement.
  const cv::Rect cells(0, 0, small.cols, small.rows);
  auto grown = [&cells](const cv::Rect& r) {
    return cv::Rect(r.x - 1, r.y - 1, r.width + 2, r.height + 2) & cells;
  };
  auto pixels = [s](const cv::Rect& r) {
    return cv::Rect(r.x * s, r.y * s, r.width * s, r.height * s);
  };
  const cv::Rect ring = hi_x >= 0
      ? pixels(grown(cv::Rect(lo_x, lo_y, hi_x - lo_x + 1, hi_y - lo_y + 1))) : cv::Rect();
  // Enlarged over the cells of both regions.
  const cv::Rect wanted = ring.area() > 0 ? (need | ring) : need;
  const cv::Rect from = grown(cv::Rect(wanted.x / s, wanted.y / s,
                                       (wanted.x + wanted.width + s - 1) / s - wanted.x / s,
                                       (wanted.y + wanted.height + s - 1) / s - wanted.y / s));
  const cv::Rect to = pixels(from);
  cv::resize(small(from), out(to), to.size(), 0.0, 0.0, cv::INTER_LINEAR);
  return ring;
}

void finish(const caves_formation& f, cv::Mat image, const cv::Mat& noise, cv::Mat out) {
  if (f.lens_blur_px > 0.0) {
    cv::GaussianBlur(image, image, cv::Size(), f.lens_blur_px, 0.0, cv::BORDER_REPLICATE);
  }
  const float read2 = static_cast<float>(f.read_noise_grey * f.read_noise_grey);
  const float gain = static_cast<float>(f.shot_noise_gain);
  thread_local cv::Mat grey;
  grey.create(image.size(), CV_8U);
  // shot and read noise in place (a float loop the compiler vectorises), then rounded and
  // saturated to 8 bits by OpenCV's (vectorised) conversion
  const int cols = image.cols;
  for (int y = 0; y < image.rows; ++y) {
    float* v = image.ptr<float>(y);
    const float* n = noise.ptr<float>(y);
    for (int x = 0; x < cols; ++x) v[x] += std::sqrt(read2 + gain * std::max(v[x], 0.0f)) * n[x];
  }
  image.convertTo(grey, CV_8U);
  thread_local std::vector<uint8_t> data;
  if (f.jpeg_quality > 0 &&
      cv::imencode(".jpg", grey, data, {cv::IMWRITE_JPEG_QUALITY, f.jpeg_quality})) {
    cv::imdecode(data, cv::IMREAD_GRAYSCALE).copyTo(out);
  } else {
    grey.copyTo(out);
  }
}

// A line kernel along the streak d (px): the image's motion during the exposure.
void motion_blur(cv::Mat& image, const double d[2]) {
  const double length = std::hypot(d[0], d[1]);
  if (length < 0.5) return;
  const int n = static_cast<int>(std::ceil(length)) * 2 + 1;
  const int c = n / 2;
  cv::Mat kernel = cv::Mat::zeros(n, n, CV_32F);
  // rounding half to even, as Python's round()
  cv::line(kernel, cv::Point(static_cast<int>(std::nearbyint(c - d[0] / 2)),
                             static_cast<int>(std::nearbyint(c - d[1] / 2))),
           cv::Point(static_cast<int>(std::nearbyint(c + d[0] / 2)),
                     static_cast<int>(std::nearbyint(c + d[1] / 2))),
           cv::Scalar(1.0), 1, cv::LINE_AA);
  kernel /= cv::sum(kernel)[0];
  cv::filter2D(image, image, -1, kernel, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
}

// The codes of one row of samples (py; sample m at px = (m + 0.5) / kSupersample - 0.5, m in
// [m0, m1)): 0 off the bitmap, 1 on a black cell, 3 on a white one. Where w > 0 along the row the
// map u = (h00 px + A) / (h20 px + W) is monotone (a ratio of affine functions), and so is t: the
// cell changes only where u or t crosses a whole number, so the row is cut there and each piece
// takes the cell of its middle sample.
void sample_row(const cv::Matx33d& h, const uint8_t* bitmap, int size, double py, int m0, int m1,
                std::vector<int>& cuts, uint8_t* code) {
  const double a = h(0, 1) * py + h(0, 2), b = h(1, 1) * py + h(1, 2), w0 = h(2, 1) * py + h(2, 2);
  auto px = [](int m) { return (m + 0.5) / kSupersample - 0.5; };
  auto code_at = [&](int m) -> uint8_t {
    const double x = px(m), w = h(2, 0) * x + w0;
    if (!(w > 0.0)) return 0;  // behind the tag's plane
    const double u = (h(0, 0) * x + a) / w, t = (h(1, 0) * x + b) / w;
    if (!(u >= 0.0 && u < size && t >= 0.0 && t < size)) return 0;
    return bitmap[static_cast<int>(t) * size + static_cast<int>(u)] != 0 ? 3 : 1;
  };
  const double wa = h(2, 0) * px(m0) + w0, wb = h(2, 0) * px(m1 - 1) + w0;
  if (!(wa > 0.0 && wb > 0.0)) {  // the row crosses the plane's horizon: sample by sample
    for (int m = m0; m < m1; ++m) code[m - m0] = code_at(m);
    return;
  }
  cuts.clear();
  for (const auto& [d, e] : {std::pair{h(0, 0), a}, std::pair{h(1, 0), b}}) {
    const double va = (d * px(m0) + e) / wa, vb = (d * px(m1 - 1) + e) / wb;
    const int k0 = std::max(0, static_cast<int>(std::floor(std::min(va, vb))) + 1);
    const int k1 = std::min(size, static_cast<int>(std::floor(std::max(va, vb))));
    for (int k = k0; k <= k1; ++k) {
      const double den = d - k * h(2, 0);
      if (den == 0.0) continue;
      // the first sample at or past the crossing (d x + e = k (h20 x + w0))
      const int m = static_cast<int>(std::ceil(((k * w0 - e) / den + 0.5) * kSupersample - 0.5));
      if (m > m0 && m < m1) cuts.push_back(m);
    }
  }
  std::sort(cuts.begin(), cuts.end());
  cuts.push_back(m1);
  int from = m0;
  for (const int to : cuts) {
    if (to <= from) continue;
    std::fill(code + (from - m0), code + (to - m0), code_at((from + to - 1) / 2));
    from = to;
  }
}

// Over the box at (x0, y0) of value's size: the tag's reflectance (0 black, 1 white)
// premultiplied by its coverage, and the coverage, from kSupersample^2 samples per pixel mapped
// into the bitmap.
void tag_layers(const uint8_t* bitmap, int size, int border, const double corners[8], int x0,
                int y0, cv::Mat value, cv::Mat cover) {
  const float lo = static_cast<float>(border), hi = static_cast<float>(size - border);
  const float extent = static_cast<float>(size);
  std::vector<cv::Point2f> pixels;
  for (int k = 0; k < 4; ++k) {
    pixels.emplace_back(static_cast<float>(corners[2 * k] - x0),
                        static_cast<float>(corners[2 * k + 1] - y0));
  }
  // pixel-centre coordinates of the box -> bitmap coordinates (cell i spans [i, i + 1))
  const cv::Matx33d h(cv::getPerspectiveTransform(
      pixels, std::vector<cv::Point2f>{{lo, lo}, {hi, lo}, {hi, hi}, {lo, hi}}));
  // the bitmap's outline in the box: each row is walked only where it crosses it
  std::vector<cv::Point2f> outline;
  cv::perspectiveTransform(std::vector<cv::Point2f>{{0.0f, 0.0f}, {extent, 0.0f},
                                                    {extent, extent}, {0.0f, extent}},
                           outline, h.inv());
  const float step = 1.0f / kSupersample, first = step / 2.0f - 0.5f;
  const float share = 1.0f / (kSupersample * kSupersample);
  value.setTo(0.0f);
  cover.setTo(0.0f);
  thread_local std::vector<uint8_t> codes;
  thread_local std::vector<int> cuts;
  codes.resize(static_cast<size_t>(kSupersample) * kSupersample * value.cols);
  for (int y = 0; y < value.rows; ++y) {
    float left = 1e30f, right = -1e30f;
    for (int j = 0; j < kSupersample; ++j) {
      const float py = y + first + j * step;
      for (int k = 0; k < 4; ++k) {
        const cv::Point2f& p = outline[k];
        const cv::Point2f& q = outline[(k + 1) % 4];
        if ((p.y - py) * (q.y - py) > 0.0f || p.y == q.y) continue;
        const float x = p.x + (py - p.y) * (q.x - p.x) / (q.y - p.y);
        left = std::min(left, x), right = std::max(right, x);
      }
    }
    const int from = std::max(0, static_cast<int>(std::floor(left)) - 1);
    const int to = std::min(value.cols, static_cast<int>(std::ceil(right)) + 2);
    if (to <= from) continue;
    const int samples = (to - from) * kSupersample;   // per row of samples
    for (int j = 0; j < kSupersample; ++j) {
      sample_row(h, bitmap, size, y + first + j * step, from * kSupersample, to * kSupersample,
                 cuts, codes.data() + static_cast<size_t>(j) * samples);
    }
    float* v = value.ptr<float>(y);
    float* c = cover.ptr<float>(y);
    for (int x = from; x < to; ++x) {
      int inside = 0, white = 0;
      for (int j = 0; j < kSupersample; ++j) {
        const uint8_t* row = codes.data() + static_cast<size_t>(j) * samples +
                             (x - from) * kSupersample;
        for (int i = 0; i < kSupersample; ++i) inside += row[i] & 1, white += row[i] >> 1;
      }
      c[x] = inside * share;
      v[x] = white * share;
    }
  }
}

}  // namespace

extern "C" {

void caves_render_weights(const caves_formation* f, const float* c, int n, double range_m,
                          float* transmission, float* halo_weight, float* veil) {
  const float r = static_cast<float>(range_m), eta = static_cast<float>(f->forward_fraction);
  const float a = static_cast<float>(f->absorption_ratio);
  const float b = static_cast<float>(f->backscatter_ratio);
  const float grey = static_cast<float>(f->veil_grey);
  // e^(-c r), e^(-a r) and e^(-beta_B r) through OpenCV's vectorised exp
  const cv::Mat t(1, n, CV_32F, transmission), h(1, n, CV_32F, halo_weight), v(1, n, CV_32F, veil);
  cv::Mat cr = scratch(kExponent, 1, n);
  cv::Mat(1, n, CV_32F, const_cast<float*>(c)).convertTo(cr, CV_32F, -r);
  cv::exp(cr, t);
  cr.convertTo(h, CV_32F, a);
  cv::exp(h, h);
  cr.convertTo(v, CV_32F, b);
  cv::exp(v, v);
  for (int i = 0; i < n; ++i) {
    halo_weight[i] = eta * (halo_weight[i] - transmission[i]);
    veil[i] = grey * (1.0f - veil[i]);
  }
}

void caves_render_halo(const caves_formation* f, const float* source, int width, int height,
                       float* out) {
  halo(*f, wrap(source, width, height), wrap(out, width, height));
}

void caves_render_finish(const caves_formation* f, const float* image, const float* noise,
                         int width, int height, uint8_t* out) {
  finish(*f, wrap(image, width, height).clone(), wrap(noise, width, height),
         cv::Mat(height, width, CV_8U, out));
}

double caves_render_reach(const caves_formation* f, const double streak[2]) {
  return 3.0 * f->lens_blur_px + std::hypot(streak[0], streak[1]) + 2.0;
}

void caves_render_tag(const caves_formation* f, const caves_background* bg,
                      const uint8_t* bitmap, int size, int border, const double corners[8],
                      double black_grey, double white_grey, double range_m,
                      const double streak[2], uint8_t* image) {
  const int width = bg->width, height = bg->height;
  // the pixels the tag with its white border may touch (caves_vision.tag_image.tag_box)
  double cx = 0.0, cy = 0.0;
  for (int k = 0; k < 4; ++k) cx += corners[2 * k] / 4.0, cy += corners[2 * k + 1] / 4.0;
  const double grow = static_cast<double>(size) / (size - 2 * border) * 1.1;
  double lx = 1e300, ly = 1e300, hx = -1e300, hy = -1e300;
  for (int k = 0; k < 4; ++k) {
    const double x = cx + (corners[2 * k] - cx) * grow, y = cy + (corners[2 * k + 1] - cy) * grow;
    lx = std::min(lx, x), hx = std::max(hx, x), ly = std::min(ly, y), hy = std::max(hy, y);
  }
  const int tx0 = std::max(static_cast<int>(std::floor(lx)) - 2, 0);
  const int ty0 = std::max(static_cast<int>(std::floor(ly)) - 2, 0);
  const int tx1 = std::min(static_cast<int>(std::ceil(hx)) + 3, width);
  const int ty1 = std::min(static_cast<int>(std::ceil(hy)) + 3, height);
  if (tx1 <= tx0 || ty1 <= ty0) return;
  const double near = caves_render_reach(f, streak);
  int x0, x1, y0, y1;
  aligned(tx0 - near, tx1 + near, width, x0, x1);
  aligned(ty0 - near, ty1 + near, height, y0, y1);
  const cv::Rect tag(tx0, ty0, tx1 - tx0, ty1 - ty0);
  cv::Mat value = scratch(kValue, tag.height, tag.width);
  cv::Mat cover = scratch(kCover, tag.height, tag.width);
  tag_layers(bitmap, size, border, corners, tx0, ty0, value, cover);
  // the halo of the tag's difference from the background, over kHaloMargin widths around it
  const double far = kHaloMargin * f->halo_px;
  int hx0, hx1, hy0, hy1;
  aligned(std::min<double>(x0, tx0 - far), std::max<double>(x1, tx1 + far), width, hx0, hx1);
  aligned(std::min<double>(y0, ty0 - far), std::max<double>(y1, ty1 + far), height, hy0, hy1);
  const cv::Rect around(hx0, hy0, hx1 - hx0, hy1 - hy0);
  // the difference is formed over the tag's box widened to whole halo cells of `around`
  const int s = halo_scale(*f);
  const int bx0 = (tx0 - hx0) / s * s, by0 = (ty0 - hy0) / s * s;
  const cv::Rect box(bx0, by0, (tx1 - hx0 + s - 1) / s * s - bx0,
                     (ty1 - hy0 + s - 1) / s * s - by0);
  cv::Mat diff = scratch(kDiff, box.height, box.width);
  diff.setTo(0.0f);
  // over the tag: its premultiplied radiance L = black cover + (white - black) value through the
  // water at its range, L e^(-c r) + cover B_inf (1 - e^(-beta_B r)) + (1 - cover) background,
  // and the halo's source eta (e^(-a r) - e^(-c r)) L - cover (the background's)
  cv::Mat formed_tag = scratch(kFormedTag, tag.height, tag.width);
  const float black = static_cast<float>(black_grey);
  const float contrast = static_cast<float>(white_grey - black_grey);
  const int n = tag.area();
  cv::Mat weights = scratch(kWeights, 4, n);   // c, then its transmission, halo weight and veil
  wrap(bg->c, width, height)(tag).copyTo(cv::Mat(tag.height, tag.width, CV_32F, weights.ptr(0)));
  caves_render_weights(f, weights.ptr<float>(0), n, range_m, weights.ptr<float>(1),
                       weights.ptr<float>(2), weights.ptr<float>(3));
  for (int y = 0; y < tag.height; ++y) {
    const size_t row = static_cast<size_t>(ty0 + y) * width + tx0;
    const float* t = weights.ptr<float>(1) + y * tag.width;
    const float* halo_w = weights.ptr<float>(2) + y * tag.width;
    const float* veil = weights.ptr<float>(3) + y * tag.width;
    const float* v = value.ptr<float>(y);
    const float* c = cover.ptr<float>(y);
    const float* direct = bg->direct + row;
    const float* source = bg->halo_source + row;
    float* out = formed_tag.ptr<float>(y);
    float* d = diff.ptr<float>(ty0 - hy0 - box.y + y) + (tx0 - hx0 - box.x);
    for (int x = 0; x < tag.width; ++x) {
      const float radiance = black * c[x] + contrast * v[x];
      out[x] = radiance * t[x] + c[x] * veil[x] + (1.0f - c[x]) * direct[x];
      d[x] = halo_w[x] * radiance - c[x] * source[x];
    }
  }
  const cv::Rect crop(x0, y0, x1 - x0, y1 - y0);
  cv::Mat halo_tag = scratch(kHaloTag, around.height, around.width);
  const cv::Rect ring = tag_halo(*f, around.size(), diff, box, crop - around.tl(), halo_tag);
  // far from the tag the halo is smooth and faint: added to the finished background there
  cv::Mat frame(height, width, CV_8U, image);
  if (ring.area() > 0) {
    cv::Mat finished = frame(ring + around.tl());
    cv::add(finished, halo_tag(ring), finished, cv::noArray(), CV_8U);   // rounded, saturated
  }
  // near it, the whole formation, with the background's halo and the tag's
  cv::Mat formed = scratch(kFormed, crop.height, crop.width);
  wrap(bg->direct, width, height)(crop).copyTo(formed);
  formed_tag.copyTo(formed(tag - crop.tl()));
  formed += wrap(bg->halo, width, height)(crop);
  formed += halo_tag(crop - around.tl());
  motion_blur(formed, streak);
  finish(*f, formed, wrap(bg->noise, width, height)(crop), frame(crop));
}

}  // extern "C"
