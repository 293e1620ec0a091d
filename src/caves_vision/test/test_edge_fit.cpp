// gtest on edge_fit.hpp: a tag's black square fitted on the linear image, alone and as the
// detector's low-contrast stage uses it.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "caves_vision/edge_fit.hpp"
#include "caves_vision/tag_detector_core.hpp"
#include "render.hpp"

using caves_test::Quad;
using caves_test::flat;
using caves_vision::DetectorParams;
using caves_vision::TagDetectorCore;
using caves_vision::fit_edges;

namespace {

constexpr int kCells = 8;  // tag36h11's black square

double worst(const std::array<double, 8>& a, const Quad& q) {
  double e = 0.0;
  for (int k = 0; k < 4; ++k) e = std::max(e, std::hypot(a[2 * k] - q[k].x, a[2 * k + 1] - q[k].y));
  return e;
}

// The quad pulled towards its centre by `fraction` of the way and shifted by (dx, dy): what the
// stretched image's gradient centroid gives (edge_fit.hpp).
std::array<double, 8> pulled_in(const Quad& q, double fraction, double dx, double dy) {
  const double cx = (q[0].x + q[1].x + q[2].x + q[3].x) / 4.0;
  const double cy = (q[0].y + q[1].y + q[2].y + q[3].y) / 4.0;
  std::array<double, 8> out;
  for (int k = 0; k < 4; ++k) {
    out[2 * k] = q[k].x + fraction * (cx - q[k].x) + dx;
    out[2 * k + 1] = q[k].y + fraction * (cy - q[k].y) + dy;
  }
  return out;
}

cv::Mat blurred(const Quad& quad, double sigma) {
  cv::Mat image = caves_test::blank(200);
  caves_test::draw_tag(image, 0, quad);
  cv::Mat linear;
  image.convertTo(linear, CV_32F);
  cv::GaussianBlur(linear, linear, cv::Size(), sigma);
  return linear;
}

}  // namespace

// A symmetric blur leaves the edge where the gradient's centroid is: from corners pulled in by
// 3 % of the way to the centre (2 % of the side was measured) and shifted, the fit finds the
// drawn ones, square or seen in perspective.
TEST(EdgeFit, BlurredEdgesAreFoundFromCornersPulledInwards) {
  const Quad perspective = {{{200.3, 150.8}, {290.6, 160.1}, {280.2, 240.7}, {195.5, 230.4}}};
  for (const Quad& quad : {caves_test::square(320.2, 240.7, 90.0, 0.4), perspective}) {
    for (const double sigma : {1.0, 3.0}) {
      std::array<double, 8> corners = pulled_in(quad, 0.03, 0.4, -0.3);
      ASSERT_GT(worst(corners, quad), 1.2);
      ASSERT_TRUE(fit_edges(blurred(quad, sigma), kCells, corners)) << "blur " << sigma;
      EXPECT_LT(worst(corners, quad), 0.25) << "blur " << sigma;
    }
  }
}

// libapriltag's quad can put one corner more than a bit cell off, out into the white margin
// (a test crop at 20 % transmission: 8.5 px on a 58 px tag). The rounds follow both of its edges
// back: the fit is not refused, else tracking by the code would keep that corner in every frame.
TEST(EdgeFit, ACornerMoreThanACellOffIsBroughtBack) {
  const Quad quad = caves_test::square(320.2, 240.7, 64.0, 0.3);
  const double cell = 64.0 / kCells;
  for (const double off : {1.2, 1.6}) {
    std::array<double, 8> corners = flat(quad);
    // corner 0 moved outwards along the diagonal from the centre
    const double cx = (quad[0].x + quad[2].x) / 2.0, cy = (quad[0].y + quad[2].y) / 2.0;
    const double r = std::hypot(quad[0].x - cx, quad[0].y - cy);
    corners[0] += off * cell * (quad[0].x - cx) / r;
    corners[1] += off * cell * (quad[0].y - cy) / r;
    ASSERT_GT(worst(corners, quad), cell);
    ASSERT_TRUE(fit_edges(blurred(quad, 1.5), kCells, corners)) << off << " cells off";
    EXPECT_LT(worst(corners, quad), 0.5) << off << " cells off";
  }
}

TEST(EdgeFit, NoEdgeOrATagOffTheImageIsRefusedLeavingTheCorners) {
  const Quad quad = caves_test::square(320.0, 240.0, 80.0);
  cv::Mat grey(480, 640, CV_32F, cv::Scalar(120.0f));
  std::array<double, 8> corners = flat(quad);
  EXPECT_FALSE(fit_edges(grey, kCells, corners));
  EXPECT_EQ(corners, flat(quad));
  const Quad off = caves_test::square(660.0, 240.0, 80.0);  // its right half beyond the image
  corners = flat(off);
  EXPECT_FALSE(fit_edges(blurred(quad, 1.0), kCells, corners));
  EXPECT_EQ(corners, flat(off));
}

// Through the detector: a tag under the low-contrast floor (12 grey levels, blurred, noisy) is
// found by the stage only; its corners are not pulled inwards, and its pose, from the fitted
// corners, is the drawn one (Pose.TranslationFromARenderedPinholeView's camera).
TEST(EdgeFit, TheStagesCornersAndPoseAreThoseOfTheDrawnTag) {
  const double fx = 533.0, cx = 319.5, cy = 239.5, size = 0.15, z = 1.0, x = 0.1, y = -0.05;
  const Quad quad = caves_test::square(cx + fx * x / z, cy + fx * y / z, fx * size / z);
  double radial = 0.0;
  int found = 0;
  for (int seed = 0; seed < 8; ++seed) {
    cv::Mat image = caves_test::blank(170);
    caves_test::draw_tag(image, 4, quad);
    image.convertTo(image, CV_8UC1, 12.0 / 255.0, 120.0);
    cv::GaussianBlur(image, image, cv::Size(), 2.0);
    caves_test::add_noise(image, 1.0, seed);
    DetectorParams p;
    p.roi_tracking = false;
    p.min_white_black_diff = 25;
    p.estimate_pose = true;
    p.tag_size_m = size;
    TagDetectorCore core(p);
    core.set_camera({fx, fx, cx, cy, image.cols, image.rows});
    const auto& ds = core.detect(caves_test::view(image));
    ASSERT_GT(core.stats().low_contrast_searches, 0);
    if (ds.size() != 1u) continue;
    ++found;
    const auto& d = ds[0];
    for (int k = 0; k < 4; ++k) {
      const double rx = quad[k].x - d.centre.x, ry = quad[k].y - d.centre.y;
      radial += ((d.corners[k].x - d.centre.x) * rx + (d.corners[k].y - d.centre.y) * ry) /
                    std::hypot(rx, ry) - std::hypot(rx, ry);
      EXPECT_LT(std::hypot(d.corners[k].x - quad[k].x, d.corners[k].y - quad[k].y), 0.8)
          << "seed " << seed << " corner " << k;
    }
    ASSERT_TRUE(d.has_pose);
    EXPECT_NEAR(d.translation[0], x, 0.005);
    EXPECT_NEAR(d.translation[1], y, 0.005);
    EXPECT_NEAR(d.translation[2], z, 0.02);
  }
  ASSERT_GE(found, 6);
  EXPECT_LT(std::abs(radial / (4.0 * found)), 0.15) << "mean radial error, px";
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
