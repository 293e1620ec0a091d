// A tracked tag that the window search missed, looked for at its predicted place by its own code
// (docs/vision.md, "Murky water: tracking by the code").
//
// libapriltag decides each bit from a single sample and needs a quad first; in murky water the
// tag's edges fade into the noise before its cells do. Where the tag was, each cell's grey is the
// mean of 4x4 samples over it, so the noise of a cell falls by 4 while its contrast stays. The
// black border and the cells the id's code says are black give a plane of black across the tag,
// the cells it says are white a plane of white (the veil and the light vary over it; the white
// margin is left out, a bright surround's halo lightens it), and the scatter of the cells about
// their planes is the noise of a cell mean, measured where it matters (texture, blur and
// compression included). A match needs
//   contrast (white - black at the centre) >= min_sigmas x that noise, and
//   the data cells thresholded half way between the planes differing from the id's code in at most
//   max_hamming bits.
// Content that is not the tag passes the code with about (1 + 36) 0.55^35 ~ 3e-8 for tag36h11
// and one bit corrected (the planes follow the code's own labels, so a noise cell lands on its
// label's side a little over half the time), 0.55^36 ~ 5e-10 with none; docs/vision.md counts the
// places and orders tried.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace caves_vision {

struct CodeMatch {
  bool found = false;
  std::array<double, 8> corners{};  // a, b, c, d as x y pairs, pixel-centre coordinates
  int hamming = 0;
  double margin = 0.0;  // mean distance of the data cells from their threshold, grey levels
  double noise = 0.0;   // scatter of the cell means about their planes, grey levels
  double sigmas = 0.0;  // contrast in those sigmas
};

class CodeCheck {
 public:
  // bitmap: total x total cells, row-major, non-zero white (apriltag_to_image); the black
  // square's corners lie `border` cells in from the bitmap's edge.
  CodeCheck(std::vector<uint8_t> bitmap, int total, int border);

  // The tag with its black square's corners near `corners` (a, b, c, d as x y pairs): the
  // predicted place, or a shift of up to 7/16 of a cell (steps of 1/4, 1/8, 1/16) that fits the
  // code with fewer bit errors or a margin larger by more than its own noise (noise / 6 over 36
  // cells: twice that), so that a still tag's corners do not wander with the noise.
  CodeMatch find(const uint8_t* data, int width, int height, int stride,
                 const std::array<double, 8>& corners, int max_hamming, double min_sigmas) const;

  // The cell means at `corners` in each of their 8 orders (4 starting corners, 2 windings), and
  // the corners in that order: what orient() judges, the same for every id of a family (its
  // bitmaps' size and border), so sampled once for all the ids looked for at a place.
  struct Orders {
    std::array<std::vector<double>, 8> means;
    std::array<std::array<double, 8>, 8> corners;
  };
  // False if part of the black square is outside the image.
  bool orders(const uint8_t* data, int width, int height, int stride,
              const std::array<double, 8>& corners, Orders& out) const;
  // The order that reads this check's code with the fewest bit errors (then the largest margin);
  // corners of the match in that order. Not found when no order has the contrast or a margin.
  CodeMatch orient(const Orders& orders, int max_hamming, double min_sigmas) const;
  // orders() then orient(): the tag at exactly `corners`, in whichever order reads the code.
  CodeMatch orient(const uint8_t* data, int width, int height, int stride,
                   const std::array<double, 8>& corners, int max_hamming,
                   double min_sigmas) const;

  // The tag at exactly `corners`, in their order (no shift).
  CodeMatch at(const uint8_t* data, int width, int height, int stride,
               const std::array<double, 8>& corners, int max_hamming, double min_sigmas) const;

 private:
  // The mean of each cell's kSamples^2 samples over the black square (row-major over the bitmap;
  // the white margin's cells, which judge() leaves out, 0); false if part of the black square is
  // outside the image.
  bool sample(const uint8_t* data, int width, int height, int stride,
              const std::array<double, 8>& corners, std::vector<double>& means) const;
  // contrast_first: refuse a negative contrast before fitting the rest (orient()).
  CodeMatch judge(const std::vector<double>& means, const std::array<double, 8>& corners,
                  int max_hamming, double min_sigmas, bool contrast_first = false) const;

  std::vector<uint8_t> bitmap_;
  int total_, border_;
  int cells_ = 0, degree_ = 0, parameters_ = 0;  // of the black square's model
  cv::Mat design_;  // cells_ x parameters_: the model's terms per cell (row-major cells)
  cv::Mat cut_;     // likewise, half way between the cell's black and white
  cv::Mat solve_;   // parameters_ x cells_: least squares, (X^T X)^-1 X^T; empty: no model
  // orders(): the given order's cell of each cell of order n, and its corner of each corner
  std::array<std::vector<int>, 8> order_cells_;
  std::array<std::array<int, 4>, 8> order_corners_{};
};

}  // namespace caves_vision
