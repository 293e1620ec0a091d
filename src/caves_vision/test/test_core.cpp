// gtest on the detector core: rendered tags with known corners, and the AprilTag library's own
// real photographs with reference corners.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "caves_vision/tag_detector_core.hpp"
#include "render.hpp"

using caves_test::Quad;
using caves_vision::Detection;
using caves_vision::DetectorParams;
using caves_vision::TagDetectorCore;

namespace {

double max_corner_error(const Detection& d, const Quad& q) {
  double worst = 0.0;
  for (int k = 0; k < 4; ++k)
    worst = std::max(worst, std::hypot(d.corners[k].x - q[k].x, d.corners[k].y - q[k].y));
  return worst;
}

DetectorParams untracked(double decimate = 2.0) {
  DetectorParams p;
  p.decimate = decimate;
  p.roi_tracking = false;
  return p;
}

// `clean` (CV_32F grey levels) filmed: normal sensor noise of `sigma` from `rng` added, row by
// row, in 8 bits.
cv::Mat filmed(const cv::Mat& clean, float sigma, std::mt19937& rng) {
  std::normal_distribution<float> noise(0.0f, sigma);
  cv::Mat image(clean.size(), CV_8UC1);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x)
      image.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(clean.at<float>(y, x) + noise(rng));
  return image;
}

const Detection* find_id(const std::vector<Detection>& ds, int id) {
  const auto d = std::find_if(ds.begin(), ds.end(), [id](const Detection& e) { return e.id == id; });
  return d == ds.end() ? nullptr : &*d;
}

struct Case {
  double cx, cy, side, yaw;
};

class RenderedTag : public ::testing::TestWithParam<Case> {};

TEST_P(RenderedTag, CornersGeometryAndYaw) {
  const Case c = GetParam();
  cv::Mat image = caves_test::blank(200);
  const Quad quad = caves_test::square(c.cx, c.cy, c.side, c.yaw);
  caves_test::draw_tag(image, 3, quad);
  TagDetectorCore core(untracked());
  const auto& ds = core.detect(caves_test::view(image));
  ASSERT_EQ(ds.size(), 1u);
  const Detection& d = ds[0];
  EXPECT_EQ(d.id, 3);
  EXPECT_LT(max_corner_error(d, quad), 0.5);
  EXPECT_NEAR(d.side_px, c.side, 0.5);
  EXPECT_NEAR(d.diagonal_px, c.side * std::sqrt(2.0), 0.7);
  EXPECT_NEAR(d.centre.x, c.cx, 0.25);
  EXPECT_NEAR(d.centre.y, c.cy, 0.25);
  EXPECT_NEAR(std::remainder(d.yaw_rad - c.yaw, 2 * M_PI), 0.0, 0.02);
  EXPECT_EQ(d.hamming, 0);
}

INSTANTIATE_TEST_SUITE_P(
    PositionsScalesRotations, RenderedTag,
    ::testing::Values(Case{319.5, 239.5, 60, 0.0}, Case{100.3, 80.7, 40, 0.3},
                      Case{500.0, 380.0, 120, -0.8}, Case{320.0, 240.0, 200, 1.6},
                      Case{250.2, 300.9, 30, 3.0}, Case{420.0, 150.0, 80, -2.5},
                      Case{60.0, 420.0, 50, 0.05}));

TEST(RenderedTagTest, PerspectiveQuad) {
  cv::Mat image = caves_test::blank(180);
  const Quad quad = {{{210.3, 150.2}, {330.8, 165.1}, {318.4, 270.6}, {200.1, 255.3}}};
  caves_test::draw_tag(image, 7, quad);
  TagDetectorCore core(untracked());
  const auto& ds = core.detect(caves_test::view(image));
  ASSERT_EQ(ds.size(), 1u);
  EXPECT_LT(max_corner_error(ds[0], quad), 0.5);
}

struct Degradation {
  const char* name;
  double blur_sigma, noise_sigma, contrast_loss;
};

class DegradedTag : public ::testing::TestWithParam<Degradation> {};

TEST_P(DegradedTag, StillFoundWithin) {
  const Degradation g = GetParam();
  cv::Mat image = caves_test::blank(170);
  const Quad quad = caves_test::square(300.4, 260.2, 70, 0.4);
  caves_test::draw_tag(image, 11, quad);
  if (g.blur_sigma > 0) cv::GaussianBlur(image, image, cv::Size(0, 0), g.blur_sigma);
  if (g.contrast_loss > 0) caves_test::reduce_contrast(image, g.contrast_loss);
  if (g.noise_sigma > 0) caves_test::add_noise(image, g.noise_sigma, 42);
  TagDetectorCore core(untracked());
  const Detection* d = find_id(core.detect(caves_test::view(image)), 11);
  ASSERT_NE(d, nullptr) << g.name;
  EXPECT_LT(max_corner_error(*d, quad), 0.5) << g.name;
}

INSTANTIATE_TEST_SUITE_P(Degradations, DegradedTag,
                         ::testing::Values(Degradation{"blur", 1.5, 0, 0},
                                           Degradation{"noise", 0, 8, 0},
                                           Degradation{"low_contrast", 0, 0, 0.8},
                                           Degradation{"all", 1.0, 4, 0.7}),
                         [](const auto& info) { return std::string(info.param.name); });

// The contrast floor of the shipped configuration (25 grey levels) keeps a washed-out tag of 40
// levels and drops one of 15, which the library's default (5) still finds.
TEST(ContrastFloor, TagsBelowMinWhiteBlackDiffAreFoundByTheLowContrastStageOnly) {
  const Quad quad = caves_test::square(300.4, 260.2, 80, 0.3);
  for (const auto& [levels, floor, stage, found] :
       std::vector<std::tuple<double, int, bool, bool>>{{40.0, 25, false, true},
                                                        {15.0, 25, false, false},
                                                        {15.0, 5, false, true},
                                                        {15.0, 25, true, true},
                                                        {4.0, 25, true, true}}) {
    cv::Mat image = caves_test::blank(170);
    caves_test::draw_tag(image, 3, quad);
    // black 0 / white 255 squeezed to `levels` grey levels around 128
    image.convertTo(image, CV_8UC1, levels / 255.0, 128.0 - levels / 2.0);
    DetectorParams p = untracked();
    p.min_white_black_diff = floor;
    p.low_contrast = stage;
    TagDetectorCore core(p);
    const auto& found_now = core.detect(caves_test::view(image));
    EXPECT_EQ(find_id(found_now, 3) != nullptr, found)
        << levels << " levels, floor " << floor << ", low-contrast stage " << stage;
    EXPECT_EQ(core.stats().low_contrast_searches > 0, stage && levels < 20.0);
  }
}

// A tag whose white border is darker than what lies behind it (U's view of S's hull against the
// bright surface): the cut between black and white lands above the border, which reads black.
TEST(LowContrast, BacklitTagIsFoundByTheCompressedStretchOnly) {
  const Quad quad = caves_test::square(320.0, 240.0, 90, 0.1);
  cv::Mat tag = caves_test::blank(255);
  caves_test::draw_tag(tag, 0, quad);
  cv::Mat white_mask = caves_test::blank(0);
  caves_test::draw_tag(white_mask, 0, quad);   // libapriltag's bitmap over black: the tag's area
  cv::Mat image(tag.size(), CV_8UC1);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const bool inside = tag.at<uint8_t>(y, x) < 255 || white_mask.at<uint8_t>(y, x) > 0;
      // surface 225 behind; the tag's white 110 and black 12 in the hull's shade
      image.at<uint8_t>(y, x) = inside ? static_cast<uint8_t>(12 + tag.at<uint8_t>(y, x) * 98 / 255)
                                       : 225;
    }
  }
  for (const bool stage : {false, true}) {
    DetectorParams p = untracked();
    p.low_contrast = stage;
    TagDetectorCore core(p);
    EXPECT_EQ(find_id(core.detect(caves_test::view(image)), 0) != nullptr, stage)
        << "low-contrast stage " << stage;
  }
}

// Two grey levels of contrast under noise of sigma 3: no single frame holds the tag, the mean
// of the last frames does (the noise falls as 1 / sqrt(frames)); once found there it stays
// found in every frame, the mean going on, and with tracking in its window of the mean alone.
// Taken away, it is not reported once the mean's frames are all without it.
TEST(LowContrast, TheMeanOfFramesFindsWhatNoFrameHolds) {
  const Quad quad = caves_test::square(300.0, 250.0, 100, 0.2);
  cv::Mat clean = caves_test::blank(255);
  caves_test::draw_tag(clean, 5, quad);
  clean.convertTo(clean, CV_32F, 2.0 / 255.0, 127.0);   // black 127, white 129
  cv::Mat empty = caves_test::blank(255);
  empty.convertTo(empty, CV_32F, 2.0 / 255.0, 127.0);
  for (const bool tracking : {false, true}) {
    std::mt19937 rng(3);
    DetectorParams p = untracked();
    p.id_whitelist = {5};
    p.roi_tracking = tracking;
    p.code_acquisition = false;  // which reads this tag's code in a single frame (its own test)
    TagDetectorCore core(p);
    int first = -1, averaged = 0, kept = 0, windowed = 0;
    constexpr int kFrames = 32, kAfter = 8;
    for (int frame = 0; frame < kFrames && (first < 0 || frame <= first + kAfter); ++frame) {
      const cv::Mat image = filmed(clean, 3.0f, rng);
      const bool found = find_id(core.detect(caves_test::view(image)), 5) != nullptr;
      if (first >= 0) {
        kept += found;
        windowed += found && !core.stats().full_frame;
      } else if (found) {
        first = frame;
        averaged = core.stats().averaged_frames;
      }
    }
    EXPECT_GE(first, 1) << "never found in " << kFrames << " frames, tracking " << tracking;
    EXPECT_GE(averaged, 2) << "found in frame " << first << " on its own";
    EXPECT_EQ(kept, kAfter) << "found again in " << kept << " of the next " << kAfter
                            << " frames, tracking " << tracking;
    EXPECT_EQ(windowed, tracking ? kAfter : 0) << "in its window of the mean";
    for (int frame = 0; frame < 2 * p.low_contrast_frames; ++frame) {
      const cv::Mat image = filmed(empty, 3.0f, rng);
      const bool found = find_id(core.detect(caves_test::view(image)), 5) != nullptr;
      EXPECT_FALSE(found && frame >= p.low_contrast_frames)
          << "reported " << frame + 1 << " frames after it was taken away";
    }
  }
}

// A faint, blurred, still tag near the limit: found in the mean of frames, then in some frames on
// its own (by its code), then in the mean again. A frame that shows the still tag on its own does
// not end the mean: it enters it, and the next frame's mean holds the frames before it too
// (ending it, the next frame would have a mean of one frame and no search of it).
TEST(LowContrast, AFrameShowingTheStillTagAloneKeepsTheMean) {
  const Quad still = caves_test::square(300.0, 250.0, 48, 0.2);
  cv::Mat clean = caves_test::blank(255);
  caves_test::draw_tag(clean, 5, still);
  cv::GaussianBlur(clean, clean, cv::Size(0, 0), 2.5);
  clean.convertTo(clean, CV_32F, 5.0 / 255.0, 128.0 - 5.0 / 2.0);   // 5 grey levels
  std::mt19937 rng(11);
  DetectorParams p = untracked();
  p.id_whitelist = {5};
  p.roi_tracking = true;
  TagDetectorCore core(p);
  // per frame: -1 not found, 0 found by its code, else the frames of the mean it was found in
  int last = -1, run = 0, before_run = -1;  // run: frames in a row found by the code
  int events = 0;
  for (int frame = 0; frame < 60; ++frame) {
    const cv::Mat image = filmed(clean, 3.0f, rng);
    const bool found = find_id(core.detect(caves_test::view(image)), 5) != nullptr;
    const caves_vision::FrameStats& s = core.stats();
    const int now = !found ? -1 : s.code_matches > 0 ? 0 : s.averaged_frames;
    if (now == 0) {
      if (run++ == 0) before_run = last;
    } else {
      if (run > 0 && before_run >= 2 && now > 0) {   // in the mean, alone, in the mean again
        ++events;
        EXPECT_GE(now, std::min(p.low_contrast_frames, before_run + run + 1))
            << "frame " << frame << ": the mean began again in the " << run
            << " frames that showed the tag alone";
      }
      run = 0;
    }
    last = now;
  }
  EXPECT_GT(events, 0) << "no frame found in the mean straight after frames found alone";
}

// The frames of a mean under way (stats().averaged_frames) after `empty` frames without a tag
// (the mean begins), the clear tag at the given offsets along x (in cells of its black square)
// and one more frame without it (the tag lost: the mean is searched).
int mean_after(int empty, const std::vector<double>& offsets_cells) {
  DetectorParams p = untracked();
  p.id_whitelist = {5};
  p.roi_tracking = true;
  TagDetectorCore core(p);
  std::mt19937 rng(3);
  const cv::Mat none = caves_test::blank(128);
  cv::Mat grey;
  none.convertTo(grey, CV_32F);
  for (int k = 0; k < empty; ++k) core.detect(caves_test::view(filmed(grey, 1.0f, rng)));
  const double side = 64.0, cell = side / 8.0;
  for (const double offset : offsets_cells) {
    cv::Mat image = caves_test::blank(128);
    caves_test::draw_tag(image, 5, caves_test::square(300.0 + offset * cell, 240.0, side));
    image.convertTo(grey, CV_32F);
    const cv::Mat seen = filmed(grey, 1.0f, rng);
    EXPECT_NE(find_id(core.detect(caves_test::view(seen)), 5), nullptr) << "at " << offset;
  }
  none.convertTo(grey, CV_32F);
  core.detect(caves_test::view(filmed(grey, 1.0f, rng)));
  return core.stats().averaged_frames;
}

// A tag found on its own while a mean is under way keeps the mean as long as it stays within
// half a cell of where it was first found in it: the centre's jitter at low contrast (a third
// of a cell from frame to frame) is not motion, and a tag just found has no motion at all.
TEST(LowContrast, TheMeanOutlastsAStillTagsJitter) {
  EXPECT_EQ(mean_after(2, {0.0, 0.35, 0.0, 0.35}), 2 + 4 + 1);
}

// A slow drift ends it once the tag is more than half a cell from where it was first found in
// the mean, though each frame moves it a fifth of a cell only: the mean would smear its cells.
TEST(LowContrast, ASlowDriftEndsTheMean) {
  EXPECT_EQ(mean_after(2, {0.0, 0.2, 0.4}), 2 + 3 + 1);
  EXPECT_EQ(mean_after(2, {0.0, 0.2, 0.4, 0.6}), 0);   // a mean of the lost frame alone
}

TEST(NoTag, TexturedImageHasNoDetection) {
  cv::Mat image(480, 640, CV_8UC1);
  cv::RNG(7).fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 3.0);
  cv::rectangle(image, {100, 100}, {220, 220}, cv::Scalar(20), cv::FILLED);  // a black square
  TagDetectorCore core(untracked());
  EXPECT_TRUE(core.detect(caves_test::view(image)).empty());
  EXPECT_TRUE(core.detect(caves_test::view(caves_test::blank(0))).empty());
}

TEST(Whitelist, OtherIdsAreIgnored) {
  cv::Mat image = caves_test::blank();
  caves_test::draw_tag(image, 5, caves_test::square(200, 200, 60));
  caves_test::draw_tag(image, 1, caves_test::square(450, 250, 60));
  DetectorParams p = untracked();
  p.id_whitelist = {1};
  TagDetectorCore core(p);
  const auto& ds = core.detect(caves_test::view(image));
  ASSERT_EQ(ds.size(), 1u);
  EXPECT_EQ(ds[0].id, 1);
  p.id_whitelist = {9};
  TagDetectorCore none(p);
  EXPECT_TRUE(none.detect(caves_test::view(image)).empty());
}

// The low-contrast stage's OpenCV filters run on as many threads as libapriltag's workers
// (one: the calling thread, no pool spinning beside it). Only one: with Debian's TBB backend a
// count once lowered to 1 is not raised again in the process (docs/parameters.md).
TEST(Params, OpenCVsThreadsFollowThreads) {
  DetectorParams p;
  p.threads = 1;
  TagDetectorCore core(p);
  EXPECT_EQ(cv::getNumThreads(), 1);
}

TEST(Params, InvalidParametersAreRefusedNamingTheParameter) {
  const std::vector<std::pair<std::function<void(DetectorParams&)>, std::string>> cases = {
      {[](DetectorParams& p) { p.family = "tag99h1"; }, "family"},
      {[](DetectorParams& p) { p.decimate = 0.5; }, "decimate"},
      {[](DetectorParams& p) { p.blur = -1; }, "blur"},
      {[](DetectorParams& p) { p.threads = 0; }, "threads"},
      {[](DetectorParams& p) { p.max_hamming = 4; }, "max_hamming"},
      {[](DetectorParams& p) { p.min_decision_margin = NAN; }, "min_decision_margin"},
      {[](DetectorParams& p) { p.id_whitelist = {-2}; }, "id_whitelist"},
      {[](DetectorParams& p) { p.decode_sharpening = -0.1; }, "decode_sharpening"},
      {[](DetectorParams& p) { p.min_white_black_diff = 300; }, "min_white_black_diff"},
      // no size given (config/vet.yaml's comes through the launch): no pose
      {[](DetectorParams& p) { p.estimate_pose = true; }, "tag_size_m"},
  };
  for (const auto& [edit, name] : cases) {
    DetectorParams p;
    edit(p);
    try {
      TagDetectorCore core(p);
      ADD_FAILURE() << name << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(name, 0), 0u) << e.what();
    }
  }
}

TEST(Tracking, WindowFollowsAMovingTagAndFallsBackOnAMiss) {
  DetectorParams p;
  p.id_whitelist = {2};
  TagDetectorCore tracked(p);
  TagDetectorCore full(untracked());
  for (int i = 0; i < 20; ++i) {
    cv::Mat image = caves_test::blank(150);
    const Quad q = caves_test::square(150 + 12.5 * i, 200 + 5.3 * i, 50 + i, 0.05 * i);
    caves_test::draw_tag(image, 2, q);
    const auto& ds = tracked.detect(caves_test::view(image));
    ASSERT_EQ(ds.size(), 1u) << "frame " << i;
    EXPECT_LT(max_corner_error(ds[0], q), 0.5) << "frame " << i;
    if (i > 0) {
      EXPECT_FALSE(tracked.stats().full_frame) << "frame " << i;
      EXPECT_EQ(tracked.stats().roi_searches, 1);
      EXPECT_LT(tracked.stats().roi_area_px, 640.0 * 480.0 / 4);
    }
  }
  // The tag jumps across the image: the window misses, the full frame finds it.
  cv::Mat image = caves_test::blank(150);
  const Quad q = caves_test::square(80, 80, 60);
  caves_test::draw_tag(image, 2, q);
  const auto& ds = tracked.detect(caves_test::view(image));
  ASSERT_EQ(ds.size(), 1u);
  EXPECT_TRUE(tracked.stats().full_frame);
  EXPECT_LT(max_corner_error(ds[0], q), 0.5);
}

// Tracking by the edges: a clear tag moving and turning is followed by its edges in every frame
// after the first, its corners within half a pixel; a turn of a fifth of a radian in one frame
// (a corner 6 px against the others, half a cell is 4) is found by the passes instead. A tag whose
// code reads at 6 to 10 sigmas (4.25 grey levels under noise of 3: 6.7-8.4) is followed by its
// edges three frames in a row, then found by the passes afresh; one under 6 sigmas (2.25 grey
// levels: 3.9-4.5) by the passes only.
TEST(Tracking, AClearTagIsFollowedByItsEdgesAFaintOneThreeFramesInFourAFainterNot) {
  DetectorParams p;
  p.id_whitelist = {2};
  TagDetectorCore core(p);
  std::mt19937 rng(5);
  auto frame = [&](const Quad& q, double contrast, float noise) {
    cv::Mat clean = caves_test::blank(255);
    caves_test::draw_tag(clean, 2, q);
    clean.convertTo(clean, CV_32F, contrast / 255.0, 128.0 - contrast / 2.0);
    return filmed(clean, noise, rng);
  };
  for (int i = 0; i < 10; ++i) {
    const Quad q = caves_test::square(200 + 6.0 * i, 220 + 2.5 * i, 64 + 0.5 * i, 0.03 * i);
    const Detection* d = find_id(core.detect(caves_test::view(frame(q, 200.0, 1.0f))), 2);
    ASSERT_NE(d, nullptr) << "frame " << i;
    EXPECT_LT(max_corner_error(*d, q), 0.5) << "frame " << i;
    EXPECT_EQ(core.stats().edge_tracks, i > 0 ? 1 : 0) << "frame " << i;
  }
  const Quad turned = caves_test::square(254, 242.5, 68.5, 0.27 + 0.2);
  const Detection* d = find_id(core.detect(caves_test::view(frame(turned, 200.0, 1.0f))), 2);
  ASSERT_NE(d, nullptr);
  EXPECT_LT(max_corner_error(*d, turned), 0.5);
  EXPECT_EQ(core.stats().edge_tracks, 0);
  EXPECT_FALSE(core.stats().full_frame);
  for (int i = 0; i < 8; ++i) {
    const Quad q = caves_test::square(254 + 2.0 * i, 242.5, 68.5, 0.47);
    const Detection* f = find_id(core.detect(caves_test::view(frame(q, 4.25, 3.0f))), 2);
    ASSERT_NE(f, nullptr) << "faint frame " << i;
    EXPECT_LT(max_corner_error(*f, q), 1.5) << "faint frame " << i;
    EXPECT_EQ(core.stats().edge_tracks, i % 4 == 3 ? 0 : 1) << "faint frame " << i;
    EXPECT_FALSE(core.stats().full_frame) << "faint frame " << i;
  }
  for (int i = 0; i < 4; ++i) {
    const Quad q = caves_test::square(270 + 2.0 * i, 242.5, 68.5, 0.47);
    const Detection* f = find_id(core.detect(caves_test::view(frame(q, 2.25, 3.0f))), 2);
    ASSERT_NE(f, nullptr) << "fainter frame " << i;
    EXPECT_LT(max_corner_error(*f, q), 2.0) << "fainter frame " << i;
    EXPECT_EQ(core.stats().edge_tracks, 0) << "fainter frame " << i;
  }
}

// A tag whose white margin the image's edge cuts off (a cell of 8 px, 4 left) is followed by its
// edges too: the code check reads the black square's cells only.
TEST(Tracking, ATagWhoseMarginTheImageCutsIsFollowedByItsEdges) {
  DetectorParams p;
  p.id_whitelist = {2};
  TagDetectorCore core(p);
  for (int i = 0; i < 4; ++i) {
    cv::Mat image = caves_test::blank(170);
    const Quad q = caves_test::square(300 + 2.0 * i, 480 - 36, 64);
    caves_test::draw_tag(image, 2, q);
    const Detection* d = find_id(core.detect(caves_test::view(image)), 2);
    ASSERT_NE(d, nullptr) << "frame " << i;
    EXPECT_LT(max_corner_error(*d, q), 0.5) << "frame " << i;
    EXPECT_EQ(core.stats().edge_tracks, i > 0 ? 1 : 0) << "frame " << i;
  }
}

// Two tags of one id, both tracked; one jumps out of its window and fades below the contrast
// floor (25 grey levels; 15 left), the other stays: the other's id being found does not find
// the first, which the full frame's low-contrast stage still looks for.
TEST(Tracking, ATagOfAnIdFoundElsewhereIsStillLookedFor) {
  DetectorParams p;
  p.id_whitelist = {3};
  p.min_white_black_diff = 25;
  TagDetectorCore core(p);
  const Quad a = caves_test::square(140, 330, 60, 0.1), b = caves_test::square(500, 330, 60);
  cv::Mat image = caves_test::blank(170);
  caves_test::draw_tag(image, 3, a);
  caves_test::draw_tag(image, 3, b);
  ASSERT_EQ(core.detect(caves_test::view(image)).size(), 2u);
  const Quad moved = caves_test::square(300, 110, 60, 0.1);
  image = caves_test::blank(170);
  caves_test::draw_tag(image, 3, moved);
  image.convertTo(image, CV_8UC1, 15.0 / 255.0, 128.0 - 15.0 / 2.0);
  caves_test::draw_tag(image, 3, b);
  const auto& ds = core.detect(caves_test::view(image));
  ASSERT_EQ(ds.size(), 2u);
  EXPECT_TRUE(core.stats().full_frame);
  double to_moved = 1e300, to_b = 1e300;
  for (const auto& d : ds) {
    to_moved = std::min(to_moved, max_corner_error(d, moved));
    to_b = std::min(to_b, max_corner_error(d, b));
  }
  EXPECT_LT(to_moved, 1.0);
  EXPECT_LT(to_b, 0.5);
}

TEST(Pose, TranslationFromARenderedPinholeView) {
  // Tag of 0.15 m, 1 m in front of a camera with fx = fy = 533: 80 px wide, centred at (x, y).
  const double fx = 533.0, cx = 319.5, cy = 239.5, size = 0.15, z = 1.0, x = 0.1, y = -0.05;
  const double side = fx * size / z;
  cv::Mat image = caves_test::blank();
  caves_test::draw_tag(image, 4, caves_test::square(cx + fx * x / z, cy + fx * y / z, side));
  DetectorParams p = untracked();
  p.estimate_pose = true;
  p.tag_size_m = size;
  TagDetectorCore core(p);
  core.set_camera({fx, fx, cx, cy, image.cols, image.rows});
  const auto& ds = core.detect(caves_test::view(image));
  ASSERT_EQ(ds.size(), 1u);
  ASSERT_TRUE(ds[0].has_pose);
  EXPECT_FALSE(core.stats().pose_refused);
  EXPECT_NEAR(ds[0].translation[0], x, 0.005);
  EXPECT_NEAR(ds[0].translation[1], y, 0.005);
  EXPECT_NEAR(ds[0].translation[2], z, 0.02);
}

TEST(Pose, NoneFromIntrinsicsOfAnotherImageSize) {
  // camera_info of 640x480 with 1280x720 images gave half the distance, silently.
  const double fx = 533.0;
  cv::Mat image = caves_test::blank(128, 1280, 720);
  caves_test::draw_tag(image, 4, caves_test::square(639.5, 359.5, 80.0));
  DetectorParams p = untracked();
  p.estimate_pose = true;
  p.tag_size_m = 0.15;
  TagDetectorCore core(p);
  core.set_camera({fx, fx, 319.5, 239.5, 640, 480});
  const auto& ds = core.detect(caves_test::view(image));
  ASSERT_EQ(ds.size(), 1u);
  EXPECT_FALSE(ds[0].has_pose);
  EXPECT_TRUE(core.stats().pose_refused);
  using caves_vision::Camera;
  for (const Camera& bad : {Camera{fx, fx, 639.5, 359.5, 0, 0},
                            Camera{std::nan(""), fx, 639.5, 359.5, 1280, 720},
                            Camera{0.0, 0.0, 0.0, 0.0, 1280, 720}}) {
    core.set_camera(bad);  // sizeless, non-finite or uncalibrated: ignored, never a pose
    const auto& again = core.detect(caves_test::view(image));
    ASSERT_EQ(again.size(), 1u);
    EXPECT_FALSE(again[0].has_pose);
  }
  core.set_camera({fx, fx, 639.5, 359.5, 1280, 720});
  const auto& sized = core.detect(caves_test::view(image));
  ASSERT_EQ(sized.size(), 1u);
  ASSERT_TRUE(sized[0].has_pose);
  EXPECT_NEAR(sized[0].translation[2], fx * 0.15 / 80.0, 0.03);
}

TEST(Pose, IntrinsicsFollowBinningAndTheRegionOfInterest) {
  const std::array<double, 9> K = {1066.0, 0.0, 639.5, 0.0, 1066.0, 359.5, 0.0, 0.0, 1.0};
  const caves_vision::Camera full = caves_vision::camera_from_info(K, 1280, 720, 0, 0, 0, 0, 0, 0);
  EXPECT_EQ(full.width, 1280);
  EXPECT_EQ(full.height, 720);
  EXPECT_DOUBLE_EQ(full.fx, 1066.0);
  const caves_vision::Camera binned =
      caves_vision::camera_from_info(K, 1280, 720, 2, 2, 0, 0, 0, 0);
  EXPECT_EQ(binned.width, 640);
  EXPECT_EQ(binned.height, 360);
  EXPECT_DOUBLE_EQ(binned.fx, 533.0);
  EXPECT_DOUBLE_EQ(binned.cx, 319.5);   // pixel centres: (639.5 + 0.5) / 2 - 0.5
  const caves_vision::Camera cropped =
      caves_vision::camera_from_info(K, 1280, 720, 1, 1, 320, 120, 640, 480);
  EXPECT_EQ(cropped.width, 640);
  EXPECT_EQ(cropped.height, 480);
  EXPECT_DOUBLE_EQ(cropped.cx, 319.5);
  EXPECT_DOUBLE_EQ(cropped.cy, 239.5);
}

// ---- The AprilTag library's own photographs (tests/data/apriltag-upstream, CC BY-SA 2.0) ----

std::string test_data_dir() {
  const char* env = std::getenv("CAVES_TEST_DATA_DIR");
  return env ? env : CAVES_DEFAULT_TEST_DATA_DIR;
}

std::vector<Quad> read_reference(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<Quad> tags;
  const std::regex number(R"([-+]?[0-9]*\.?[0-9]+)");
  for (std::string line; std::getline(in, line);) {
    std::vector<double> v;
    for (std::sregex_iterator it(line.begin(), line.end(), number), end; it != end; ++it)
      v.push_back(std::stod(it->str()));
    if (v.size() != 9) continue;
    // Reference: p[0..3] in libapriltag's pixel convention; ours: a..d = p[3..0] - 0.5.
    Quad q;
    for (int k = 0; k < 4; ++k) q[3 - k] = {v[1 + 2 * k] - 0.5, v[2 + 2 * k] - 0.5};
    tags.push_back(q);
  }
  return tags;
}

TEST(RealPhotographs, AtLeast95PercentOfReferenceTagsWithin1px) {
  const std::string dir = test_data_dir() + "/apriltag-upstream/";
  const std::vector<std::string> names = {"33369213973_9d9bb4cc96_c", "34085369442_304b6bafd9_c",
                                          "34139872896_defdb2f8d9_c"};
  DetectorParams p = untracked(1.0);  // as the reference was made: decimate 1, no edge refinement
  p.refine_edges = false;
  p.min_decision_margin = 0.0;
  int total = 0, matched = 0;
  for (const auto& name : names) {
    cv::Mat image = cv::imread(dir + name + ".jpg", cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(image.empty()) << "cannot read " << dir << name << ".jpg (set CAVES_SHARED_DIR)";
    const std::vector<Quad> reference = read_reference(dir + name + ".txt");
    TagDetectorCore core(p);
    const auto& ds = core.detect(caves_test::view(image));
    for (const Quad& q : reference) {
      ++total;
      double best = 1e9;
      for (const auto& d : ds) best = std::min(best, max_corner_error(d, q));
      matched += best <= 1.0;
    }
  }
  EXPECT_EQ(total, 47);
  EXPECT_GE(matched, 0.95 * total) << matched << " of " << total << " within 1 px";
  RecordProperty("matched", matched);
  std::cout << "real photographs: " << matched << " of " << total << " tags within 1 px\n";
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}

// Images too small to hold a tag crashed libapriltag (apriltag_quad_thresh) at 1x1, 640x1 and,
// at the default decimation, 3x3 and 4x4: they are now not searched, and said so.
TEST(Hostile, ImagesTooSmallForATagAreNotSearched) {
  for (double decimate : {1.0, 2.0, 4.0}) {
    DetectorParams p;
    p.decimate = decimate;
    TagDetectorCore core(p);
    for (auto [w, h] : std::vector<std::pair<int, int>>{{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4},
                                                        {640, 1}, {1, 480}, {640, 7}, {15, 15},
                                                        {17, 5}}) {
      std::vector<uint8_t> pixels(static_cast<size_t>(std::max(1, w * h)), 128);
      EXPECT_TRUE(core.detect({pixels.data(), w, h, w}).empty()) << w << "x" << h;
      EXPECT_TRUE(core.stats().too_small) << w << "x" << h << " at decimate " << decimate;
    }
    std::vector<uint8_t> big(640 * 480, 128);
    core.detect({big.data(), 640, 480, 640});
    EXPECT_FALSE(core.stats().too_small);
  }
}

// Bounded fuzz: random sizes (0-4 px and odd shapes included), strides and random bytes, with
// and without tracking, never crash; a rendered tag among them is still found afterwards.
TEST(Hostile, RandomSizesStridesAndBytesNeverCrash) {
  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> small(0, 4), side(0, 700), pad(0, 9), byte(0, 255);
  // with a whitelist, every frame without the tag goes through acquisition by the code too
  for (const auto& [tracking, whitelist] : std::vector<std::pair<bool, std::vector<int>>>{
           {false, {}}, {true, {}}, {true, {0}}}) {
    DetectorParams p;
    p.roi_tracking = tracking;
    p.id_whitelist = whitelist;
    TagDetectorCore core(p);
    for (int i = 0; i < 300; ++i) {
      const int w = i % 3 == 0 ? small(rng) : side(rng), h = i % 3 == 1 ? small(rng) : side(rng) / 2;
      const int stride = w + pad(rng);
      std::vector<uint8_t> pixels(static_cast<size_t>(std::max(1, stride * h)));
      std::generate(pixels.begin(), pixels.end(), [&] { return static_cast<uint8_t>(byte(rng)); });
      core.detect({pixels.data(), w, h, stride});
    }
    cv::Mat scene = caves_test::blank();
    caves_test::draw_tag(scene, 0, caves_test::square(320, 240, 80));
    EXPECT_EQ(core.detect(caves_test::view(scene)).size(), 1u);
  }
}
