// Render mode's image formation (render.h; the model and its sources: caves_sim/water.py and
// docs/simulation.md). The crop arithmetic follows caves_sim/render.py's description.
#include "caves_sim/render.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace {

constexpr int kHaloScale = 4;       // the halo is smooth: blurred at 1/4 resolution
constexpr int kBlock = 8;           // JPEG block: a grey JPEG codes every block on its own
constexpr double kHaloMargin = 2.5; // crop margin in halo standard deviations (the rest < 1 %)
constexpr int kSupersample = 2;     // the tag's coverage: 2x2 samples per pixel
// The samples' offset from the pixel's centre, (1 - 1/kSupersample) / 2 px along each axis, with a
// quarter more for the map's curvature over it (tag_layers' single-sample test).
constexpr float kSampleReach = 1.25f * (1.0f - 1.0f / kSupersample) / 2.0f;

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

// out (source's size, CV_32F) = G_halo * source.
void halo(const caves_formation& f, const cv::Mat& source, cv::Mat out) {
  if (f.halo_px <= 0.0) {
    out.setTo(0.0f);
    return;
  }
  cv::Mat small = scratch(kSmall, std::max(1, source.rows / kHaloScale),
                          std::max(1, source.cols / kHaloScale));
  cv::resize(source, small, small.size(), 0.0, 0.0, cv::INTER_AREA);
  cv::GaussianBlur(small, small, cv::Size(), f.halo_px / kHaloScale, 0.0, cv::BORDER_REPLICATE);
  cv::resize(small, out, source.size(), 0.0, 0.0, cv::INTER_LINEAR);
}

// The halo of the tag's difference from the background over `area` (whole halo blocks): G_halo *
// source, where source is given over `box` and zero elsewhere (area's coordinates; box of whole
// blocks). Equal to halo() of the whole area where it is computed: only box's blocks are shrunk
// (a block's mean depends on that block alone), and `out` (area's size) is enlarged over `need`
// and wherever the halo reaches half a grey level (a block of the enlarged halo is a mix of its
// own and its neighbours' blurred values; elsewhere a finished pixel plus the halo rounds to
// itself). Returns that second region.
cv::Rect tag_halo(const caves_formation& f, cv::Size area, const cv::Mat& source, cv::Rect box,
                  cv::Rect need, cv::Mat out) {
  if (f.halo_px <= 0.0) {
    out(need).setTo(0.0f);
    return {};
  }
  const int s = kHaloScale;
  cv::Mat small = scratch(kSmall, area.height / s, area.width / s);
  small.setTo(0.0f);
  const cv::Rect shrunk(box.x / s, box.y / s, box.width / s, box.height / s);
  cv::resize(source, small(shrunk), shrunk.size(), 0.0, 0.0, cv::INTER_AREA);
  cv::GaussianBlur(small, small, cv::Size(), f.halo_px / s, 0.0, cv::BORDER_REPLICATE);
  int lo_x = small.cols, lo_y = small.rows, hi_x = -1, hi_y = -1;
  for (int y = 0; y < small.rows; ++y) {
    const float* v = small.ptr<float>(y);
    for (int x = 0; x < small.cols; ++x) {
      if (std::abs(v[x]) < 0.5f) continue;
      lo_x = std::min(lo_x, x), hi_x = std::max(hi_x, x);
      lo_y = std::min(lo_y, y), hi_y = std::max(hi_y, y);
    }
  }
  // Regions of blocks and one block more around them (within the area), so that each of their
  // pixels mixes the same neighbours as in the whole area's enlargement.
  const cv::Rect blocks(0, 0, small.cols, small.rows);
  auto grown = [&blocks](const cv::Rect& r) {
    return cv::Rect(r.x - 1, r.y - 1, r.width + 2, r.height + 2) & blocks;
  };
  auto pixels = [s](const cv::Rect& r) {
    return cv::Rect(r.x * s, r.y * s, r.width * s, r.height * s);
  };
  const cv::Rect ring = hi_x >= 0
      ? pixels(grown(cv::Rect(lo_x, lo_y, hi_x - lo_x + 1, hi_y - lo_y + 1))) : cv::Rect();
  // Enlarged over the blocks of both regions.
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
  const int cols = image.cols;   // a local: the stores through uint8_t* could alias a member
  for (int y = 0; y < image.rows; ++y) {
    const float* v = image.ptr<float>(y);
    const float* n = noise.ptr<float>(y);
    uint8_t* o = grey.ptr<uint8_t>(y);
    for (int x = 0; x < cols; ++x) {
      const float sigma = std::sqrt(read2 + gain * std::max(v[x], 0.0f));
      o[x] = static_cast<uint8_t>(std::clamp(v[x] + sigma * n[x] + 0.5f, 0.0f, 255.0f));
    }
  }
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
  const float h00 = static_cast<float>(h(0, 0)), h01 = static_cast<float>(h(0, 1));
  const float h02 = static_cast<float>(h(0, 2)), h10 = static_cast<float>(h(1, 0));
  const float h11 = static_cast<float>(h(1, 1)), h12 = static_cast<float>(h(1, 2));
  const float h20 = static_cast<float>(h(2, 0)), h21 = static_cast<float>(h(2, 1));
  const float h22 = static_cast<float>(h(2, 2));
  value.setTo(0.0f);
  cover.setTo(0.0f);
  for (int y = 0; y < value.rows; ++y) {
    float u0[kSupersample], t0[kSupersample], w0[kSupersample];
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
      u0[j] = h01 * py + h02, t0[j] = h11 * py + h12, w0[j] = h21 * py + h22;
    }
    float* v = value.ptr<float>(y);
    float* c = cover.ptr<float>(y);
    const int from = std::max(0, static_cast<int>(std::floor(left)) - 1);
    const int to = std::min(value.cols, static_cast<int>(std::ceil(right)) + 2);
    const float yc = static_cast<float>(y);
    const float uc0 = h01 * yc + h02, tc0 = h11 * yc + h12, wc0 = h21 * yc + h22;
    for (int x = from; x < to; ++x) {
      // The pixel's centre and how far (in bitmap cells) its samples can lie from it: the
      // map's derivatives times the samples' offset, with a quarter to spare. If that reach
      // stays inside one cell of the bitmap, every sample reads that cell: one sample serves.
      const float xc = static_cast<float>(x);
      const float wc = h20 * xc + wc0;
      if (wc > 0.0f) {
        const float inv = 1.0f / wc;
        const float u = (h00 * xc + uc0) * inv, t = (h10 * xc + tc0) * inv;
        const float reach = kSampleReach * inv;
        const float reach_u = reach * (std::abs(h00 - u * h20) + std::abs(h01 - u * h21));
        const float reach_t = reach * (std::abs(h10 - t * h20) + std::abs(h11 - t * h21));
        const float ul = u - reach_u, uh = u + reach_u, tl = t - reach_t, th = t + reach_t;
        // (all four are >= 0 there, so truncation is their floor)
        if (ul >= 0.0f && uh < extent && tl >= 0.0f && th < extent &&
            static_cast<int>(ul) == static_cast<int>(uh) &&
            static_cast<int>(tl) == static_cast<int>(th)) {
          c[x] = 1.0f;
          v[x] = bitmap[static_cast<int>(t) * size + static_cast<int>(u)] != 0 ? 1.0f : 0.0f;
          continue;
        }
      }
      int inside = 0, white = 0;
      for (int j = 0; j < kSupersample; ++j) {
        for (int i = 0; i < kSupersample; ++i) {
          const float px = x + first + i * step;
          const float w = h20 * px + w0[j];
          if (!(w > 0.0f)) continue;  // behind the tag's plane
          const float inv = 1.0f / w;
          const float u = (h00 * px + u0[j]) * inv, t = (h10 * px + t0[j]) * inv;
          if (!(u >= 0.0f && u < extent && t >= 0.0f && t < extent)) continue;
          ++inside;
          white += bitmap[static_cast<int>(t) * size + static_cast<int>(u)] != 0;
        }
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
  const double near = 3.0 * f->lens_blur_px + std::hypot(streak[0], streak[1]) + 2.0;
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
  // the difference is formed over the tag's box widened to whole halo blocks of `around`
  const int s = kHaloScale;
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
