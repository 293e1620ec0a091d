// gtest on acquisition by the code: the code check's orders (code_check.hpp), the dark squares
// (dark_squares.hpp) and the detector finding a faint tag no libapriltag pass finds.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <vector>

#include <opencv2/imgproc.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include "caves_vision/code_check.hpp"
#include "caves_vision/contrast.hpp"
#include "caves_vision/dark_squares.hpp"
#include "caves_vision/tag_detector_core.hpp"
#include "render.hpp"

using caves_test::Quad;
using caves_test::flat;
using caves_vision::CodeCheck;
using caves_vision::Detection;
using caves_vision::DetectorParams;
using caves_vision::TagDetectorCore;

namespace {

// The largest corner distance, over the 4 starting corners of `a`.
double distance_any_start(const std::array<double, 8>& a, const Quad& q) {
  double best = 1e300;
  for (int r = 0; r < 4; ++r) {
    double worst = 0.0;
    for (int k = 0; k < 4; ++k) {
      const int j = (k + r) % 4;
      worst = std::max(worst, std::hypot(a[2 * j] - q[k].x, a[2 * j + 1] - q[k].y));
    }
    best = std::min(best, worst);
  }
  return best;
}

CodeCheck check_of(int id) {
  apriltag_family_t* family = tag36h11_create();
  image_u8_t* drawn = apriltag_to_image(family, id);
  std::vector<uint8_t> bitmap(static_cast<size_t>(drawn->width) * drawn->height);
  for (int y = 0; y < drawn->height; ++y)
    for (int x = 0; x < drawn->width; ++x)
      bitmap[static_cast<size_t>(y) * drawn->width + x] = drawn->buf[y * drawn->stride + x];
  const int total = drawn->width, border = (total - family->width_at_border) / 2;
  std::free(drawn->buf);
  std::free(drawn);
  tag36h11_destroy(family);
  return CodeCheck(std::move(bitmap), total, border);
}

// Tag `id` of black-square side `side` at `quad` (and whatever `more` draws, in black and white),
// its contrast squeezed to `levels` grey levels around 128, blurred by `blur` px (the water's
// halo, the lens) and under noise of `noise`.
cv::Mat faint(int id, const Quad& quad, double levels, double blur, double noise, int seed,
              const std::function<void(cv::Mat&)>& more = {}) {
  cv::Mat image = caves_test::blank(255);
  caves_test::draw_tag(image, id, quad);
  if (more) more(image);
  image.convertTo(image, CV_8UC1, levels / 255.0, 128.0 - levels / 2.0);
  if (blur > 0.0) cv::GaussianBlur(image, image, cv::Size(), blur);
  caves_test::add_noise(image, noise, seed);
  return image;
}

// The image's candidate black squares (its noise measured, smoothed as the detector does).
std::vector<std::array<double, 8>> candidates(const cv::Mat& image) {
  cv::Mat grey, smoothed;
  image.convertTo(grey, CV_32F);
  cv::GaussianBlur(grey, smoothed, cv::Size(), 1.5);
  const double noise = caves_vision::noise_sigma(image.data, image.cols, image.rows,
                                                 static_cast<int>(image.step));
  return caves_vision::dark_squares(smoothed, 1.5, noise);
}

// The candidate nearest to `quad` (distance_any_start), or 1e300.
double nearest(const std::vector<std::array<double, 8>>& squares, const Quad& quad) {
  double best = 1e300;
  for (const auto& s : squares) best = std::min(best, distance_any_start(s, quad));
  return best;
}

DetectorParams whitelisted(int id, bool acquisition) {
  DetectorParams p;
  p.id_whitelist = {id};
  p.roi_tracking = false;
  p.low_contrast_frames = 1;  // frame by frame: the mean of frames would find some of them too
  p.code_acquisition = acquisition;
  return p;
}

// The same detections, corners equal to the bit.
::testing::AssertionResult same_corners(const std::vector<Detection>& a,
                                        const std::vector<Detection>& b) {
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure() << a.size() << " detections against " << b.size();
  }
  for (size_t i = 0; i < a.size(); ++i) {
    for (int k = 0; k < 4; ++k) {
      if (a[i].corners[k].x != b[i].corners[k].x || a[i].corners[k].y != b[i].corners[k].y) {
        return ::testing::AssertionFailure() << "detection " << i << ", corner " << k << ": ("
                                             << a[i].corners[k].x << ", " << a[i].corners[k].y
                                             << ") against (" << b[i].corners[k].x << ", "
                                             << b[i].corners[k].y << ")";
      }
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace

// Whatever order the corners come in (4 starting corners, 2 windings), the code reads in the
// tag's own order only: a, b, c, d as drawn.
TEST(Orient, EveryOrderOfTheCornersGivesTheTagsOwnOrder) {
  const Quad quad = caves_test::square(320.0, 240.0, 96.0, 0.4);
  cv::Mat image = caves_test::blank(200);
  caves_test::draw_tag(image, 7, quad);
  const CodeCheck check = check_of(7);
  const std::array<double, 8> corners = flat(quad);
  for (int mirrored = 0; mirrored < 2; ++mirrored) {
    for (int r = 0; r < 4; ++r) {
      std::array<double, 8> given;
      for (int k = 0; k < 4; ++k) {
        const int j = mirrored ? (r - k + 4) % 4 : (r + k) % 4;
        given[2 * k] = corners[2 * j], given[2 * k + 1] = corners[2 * j + 1];
      }
      const auto m = check.orient(image.data, image.cols, image.rows,
                                  static_cast<int>(image.step), given, 0, 2.0);
      ASSERT_TRUE(m.found) << "order " << r << (mirrored ? " mirrored" : "");
      EXPECT_EQ(m.hamming, 0);
      for (int k = 0; k < 8; ++k) EXPECT_NEAR(m.corners[k], corners[k], 1e-9) << "order " << r;
    }
  }
  // another id's code is not there in any order
  const auto other = check_of(8).orient(image.data, image.cols, image.rows,
                                        static_cast<int>(image.step), corners, 1, 2.0);
  EXPECT_FALSE(other.found);
}

// A tag of 8 grey levels under noise of 3, blurred: its black square is one of the candidates,
// within 3 px (before any edge fit), at either smoothing; a flat noisy frame gives none.
TEST(DarkSquares, AFaintTagsBlackSquareIsACandidate) {
  const Quad quad = caves_test::square(300.0, 250.0, 70.0, 0.25);
  for (int seed = 0; seed < 5; ++seed) {
    const auto squares = candidates(faint(0, quad, 8.0, 2.0, 3.0, seed));
    EXPECT_LT(nearest(squares, quad), 3.0) << "seed " << seed << ": " << squares.size()
                                           << " candidates";
  }
  cv::Mat flat_frame = caves_test::blank(128);
  caves_test::add_noise(flat_frame, 3.0, 1);
  EXPECT_TRUE(candidates(flat_frame).empty());
}

// The same faint tag with a dark blob beside it, joined to its black square by a neck 2 px wide
// (a shadow, a seam, the noise's own dark speckle): the mask's blob is tag, neck and blob, whose
// hull is no quadrilateral, and only the opened mask (dark_squares.cpp) still holds the square
// on its own.
TEST(DarkSquares, ASquareJoinedToADarkBlobByANeckIsACandidate) {
  const Quad quad = caves_test::square(300.0, 250.0, 70.0, 0.25);
  auto blob_and_neck = [](cv::Mat& image) {
    cv::circle(image, cv::Point(420, 250), 22, cv::Scalar(0), cv::FILLED, cv::LINE_AA);
    cv::line(image, cv::Point(330, 250), cv::Point(405, 250), cv::Scalar(0), 2, cv::LINE_AA);
  };
  for (int seed = 0; seed < 5; ++seed) {
    const auto squares = candidates(faint(0, quad, 8.0, 2.0, 3.0, seed, blob_and_neck));
    EXPECT_LT(nearest(squares, quad), 3.0) << "seed " << seed << ": " << squares.size()
                                           << " candidates";
  }
}

// A tag of 5 grey levels, blurred by 2 px, under noise of 3, frame by frame: libapriltag's passes
// (plain and the low-contrast stage) find it in at most half the frames, with acquisition by the
// code it is found in all but one at most, each within 4 px and typically within 2; never another
// id, nor on tag-free frames.
TEST(CodeAcquisition, FindsTheWhitelistedTagWhereNoQuadIs) {
  const Quad quad = caves_test::square(300.0, 250.0, 70.0, 0.25);
  constexpr int kSeeds = 12;
  int stage_only = 0, acquired = 0, wrong = 0;
  std::vector<double> errors;  // of the acquired tags' farthest corner, px
  for (int seed = 0; seed < kSeeds; ++seed) {
    const cv::Mat image = faint(0, quad, 5.0, 2.0, 3.0, seed);
    TagDetectorCore without(whitelisted(0, false)), with(whitelisted(0, true)),
        other(whitelisted(1, true));
    DetectorParams all = whitelisted(0, true);
    all.id_whitelist.clear();
    TagDetectorCore unlisted(all);
    stage_only += !without.detect(caves_test::view(image)).empty();
    const auto& found = with.detect(caves_test::view(image));
    if (!found.empty()) {
      ++acquired;
      Quad corners;
      for (int k = 0; k < 4; ++k) corners[k] = found[0].corners[k];
      errors.push_back(distance_any_start(flat(corners), quad));
    }
    wrong += !other.detect(caves_test::view(image)).empty();
    const auto& any_id = unlisted.detect(caves_test::view(image));
    wrong += static_cast<int>(std::count_if(any_id.begin(), any_id.end(),
                                            [](const caves_vision::Detection& d) {
                                              return d.id != 0;
                                            }));
  }
  EXPECT_LE(stage_only, kSeeds / 2) << "libapriltag's passes found it in " << stage_only;
  EXPECT_GE(acquired, kSeeds - 1) << "found in " << acquired << " of " << kSeeds;
  // the photographs' criterion (4 px, under half of this tag's 8.75-px cells) for every frame;
  // the typical frame within 2 px (over 60 seeds: median 1.6, a tenth beyond 2.5)
  ASSERT_FALSE(errors.empty());
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors.back(), 4.0) << "an acquired tag's corner off by " << errors.back() << " px";
  EXPECT_LT(errors[errors.size() / 2], 2.0) << "median corner error " << errors[errors.size() / 2];
  EXPECT_EQ(wrong, 0);
  // tag-free frames: noise, texture, a checkerboard and black squares, all at low contrast
  for (int seed = 0; seed < 6; ++seed) {
    cv::Mat clutter(480, 640, CV_8UC1);
    cv::RNG rng(seed);
    rng.fill(clutter, cv::RNG::UNIFORM, 0, 256);
    cv::GaussianBlur(clutter, clutter, cv::Size(), 1.0 + seed);
    for (int k = 0; k < 12; ++k) {
      const int x = rng.uniform(0, 560), y = rng.uniform(0, 400), s = rng.uniform(20, 90);
      cv::rectangle(clutter, {x, y}, {x + s, y + s}, cv::Scalar(rng.uniform(0, 256)), cv::FILLED);
    }
    for (int y = 0; y < 480; ++y)
      for (int x = 0; x < 200; ++x)
        clutter.at<uint8_t>(y, x) = ((x / 30 + y / 30) % 2) ? 220 : 30;
    clutter.convertTo(clutter, CV_8UC1, 0.08, 118.0);
    caves_test::add_noise(clutter, 3.0, seed);
    TagDetectorCore core(whitelisted(0, true));
    EXPECT_TRUE(core.detect(caves_test::view(clutter)).empty()) << "tag-free frame " << seed;
  }
}

// Two tags of id 0, both tracked; one jumps out of its window and fades to 5 grey levels, the
// other stays clear. The other being found does not find the first: acquisition by the code
// still looks for id 0, finds the faint tag, and reports the clear one, which its candidates
// also hold, only once.
TEST(CodeAcquisition, ATagOfAnIdFoundElsewhereIsAcquiredAndTheOtherNotRepeated) {
  const Quad clear = caves_test::square(520.0, 380.0, 60.0);
  const Quad first = caves_test::square(120.0, 380.0, 60.0);
  const Quad faint_place = caves_test::square(300.0, 150.0, 70.0, 0.25);
  constexpr int kSeeds = 6;
  int acquired = 0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    DetectorParams p = whitelisted(0, true);
    p.roi_tracking = true;
    TagDetectorCore core(p);
    cv::Mat image = caves_test::blank(255);
    caves_test::draw_tag(image, 0, first);
    caves_test::draw_tag(image, 0, clear);
    ASSERT_EQ(core.detect(caves_test::view(image)).size(), 2u);
    image = faint(0, faint_place, 5.0, 2.0, 3.0, seed);
    caves_test::draw_tag(image, 0, clear);
    const auto& found = core.detect(caves_test::view(image));
    ASSERT_LE(found.size(), 2u) << "seed " << seed;
    int near_clear = 0;
    for (const auto& d : found) {
      Quad corners;
      for (int k = 0; k < 4; ++k) corners[k] = d.corners[k];
      near_clear += distance_any_start(flat(corners), clear) < 2.0;
      acquired += distance_any_start(flat(corners), faint_place) < 4.0;
    }
    EXPECT_EQ(near_clear, 1) << "seed " << seed;
  }
  EXPECT_GE(acquired, kSeeds - 1) << "the faint tag found in " << acquired << " of " << kSeeds;
}

// One place's cells, sampled once in their 8 orders, serve every id of the family: each id's
// check judges them as its own orient() would, and acquisition among several whitelisted ids
// finds the tag exactly where acquisition of its id alone does.
TEST(CodeAcquisition, OnePlaceSampledOnceServesEveryWhitelistedId) {
  const Quad quad = caves_test::square(300.0, 250.0, 70.0, 0.25);
  const cv::Mat image = faint(0, quad, 5.0, 2.0, 3.0, 4);
  CodeCheck::Orders orders;
  ASSERT_TRUE(check_of(0).orders(image.data, image.cols, image.rows,
                                 static_cast<int>(image.step), flat(quad), orders));
  for (const int id : {0, 3, 8}) {
    const CodeCheck check = check_of(id);
    const auto direct = check.orient(image.data, image.cols, image.rows,
                                     static_cast<int>(image.step), flat(quad), 2, 0.0);
    const auto shared = check.orient(orders, 2, 0.0);
    EXPECT_EQ(direct.found, id == 0) << "id " << id;
    EXPECT_EQ(shared.found, direct.found) << "id " << id;
    EXPECT_EQ(shared.hamming, direct.hamming) << "id " << id;
    EXPECT_EQ(shared.margin, direct.margin) << "id " << id;
    EXPECT_EQ(shared.corners, direct.corners) << "id " << id;
  }
  TagDetectorCore alone(whitelisted(0, true));
  DetectorParams several = whitelisted(0, true);
  several.id_whitelist = {3, 8, 0, 11};
  TagDetectorCore among(several);
  const auto& a = alone.detect(caves_test::view(image));
  const auto& b = among.detect(caves_test::view(image));
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].id, 0);
  EXPECT_TRUE(same_corners(b, a));
}

// Tag-free frames searched whole: for the first low_contrast_frames all four of the
// low-contrast stage's full-frame searches run (the first frame's mean holds one frame: two),
// then one a frame, in turn: the frame normalised, the mean normalised and the two acquisitions
// once in every four frames. Without the mean, the frame's two alternate; without
// low_contrast_spread all run every frame.
TEST(Lost, AfterAMeansSpanTheFullFrameSearchesRunOneAFrameInTurn) {
  struct Case {
    int frames;
    bool spread;
    int cycle;  // stages run in turn (0: all, every frame)
  };
  for (const Case c : {Case{8, true, 4}, Case{1, true, 2}, Case{8, false, 0}, Case{5, true, 4}}) {
    DetectorParams p = whitelisted(0, true);
    p.low_contrast_frames = c.frames;
    p.low_contrast_spread = c.spread;
    TagDetectorCore core(p);
    std::vector<std::pair<int, bool>> turns;  // (normalised searches, of the mean) a frame
    for (int frame = 0; frame < c.frames + 4 * 4; ++frame) {
      cv::Mat image = caves_test::blank(130);
      caves_test::add_noise(image, 3.0, 100 + frame);
      ASSERT_TRUE(core.detect(caves_test::view(image)).empty());
      const auto& st = core.stats();
      ASSERT_TRUE(st.full_frame);
      const int all = c.frames > 1 ? (frame == 0 ? 2 : 4) : 2;
      if (frame < c.frames || c.cycle == 0) {
        EXPECT_EQ(st.whole_stages, all) << "frame " << frame << " of " << c.frames;
        EXPECT_FALSE(st.in_turn) << "frame " << frame << " of " << c.frames;
        continue;
      }
      EXPECT_EQ(st.whole_stages, 1) << "frame " << frame << " of " << c.frames;
      EXPECT_TRUE(st.in_turn) << "frame " << frame << " of " << c.frames;
      turns.emplace_back(st.low_contrast_searches, st.averaged_frames > 0);
    }
    if (c.cycle == 0) continue;
    ASSERT_EQ(turns.size(), 16u);
    for (size_t k = c.cycle; k < turns.size(); ++k) {
      EXPECT_EQ(turns[k], turns[k - c.cycle]) << "turn " << k << ", cycle " << c.cycle;
    }
    const auto count = [&](std::pair<int, bool> t) {
      return std::count(turns.begin(), turns.begin() + c.cycle, t);
    };
    EXPECT_EQ(count({1, false}), 1);                   // the frame normalised
    EXPECT_EQ(count({1, true}), c.cycle == 4 ? 1 : 0);  // the mean normalised
    EXPECT_EQ(count({0, false}), c.cycle / 2);          // the acquisitions
  }
}

// The faint tag only acquisition by the code finds (5 grey levels) appears after 20 tag-free
// frames, and stays: searched one stage a frame, it is found within a cycle of the four stages,
// where every stage every frame finds it at once; the next tag-free frame is searched by all.
TEST(Lost, ATagAppearingAfterALongLossIsFoundWithinACycle) {
  const Quad quad = caves_test::square(300.0, 250.0, 70.0, 0.25);
  constexpr int kSeeds = 6;
  int found_at_once = 0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    DetectorParams p = whitelisted(0, true);
    p.low_contrast_frames = 8;
    TagDetectorCore spread(p);
    p.low_contrast_spread = false;
    TagDetectorCore every(p);
    for (int frame = 0; frame < 20; ++frame) {
      cv::Mat image = caves_test::blank(130);
      caves_test::add_noise(image, 3.0, 200 + frame);
      ASSERT_TRUE(spread.detect(caves_test::view(image)).empty());
      ASSERT_TRUE(every.detect(caves_test::view(image)).empty());
    }
    const cv::Mat tag = faint(0, quad, 5.0, 2.0, 3.0, seed);
    if (every.detect(caves_test::view(tag)).empty()) continue;
    ++found_at_once;
    int late = 0;
    while (late < 4 && spread.detect(caves_test::view(tag)).empty()) ++late;
    EXPECT_LT(late, 4) << "seed " << seed << ": not found in 4 frames";
    const auto& found = spread.detect(caves_test::view(tag));
    ASSERT_EQ(found.size(), 1u) << "seed " << seed;
    Quad corners;
    for (int k = 0; k < 4; ++k) corners[k] = found[0].corners[k];
    EXPECT_LT(distance_any_start(flat(corners), quad), 4.0) << "seed " << seed;
    // found, the tags are no longer missing: the next tag-free frame is searched by all stages
    cv::Mat image = caves_test::blank(130);
    caves_test::add_noise(image, 3.0, 300 + seed);
    spread.detect(caves_test::view(image));
    EXPECT_GE(spread.stats().whole_stages, 2) << "seed " << seed;
  }
  EXPECT_GE(found_at_once, kSeeds - 1);
}

// Frames the caller knows to be without the wanted tag (detect()'s wanted_out_of_view, a
// simulator's ground truth) skip the full-frame searches but move the state on as searching them
// would: a detector told so finds a faint tag appearing later in the same frame and at the same
// corners as one that searched every frame, and then loses it alike.
TEST(Lost, FramesKnownWithoutTheTagSkipTheSearchesAndLeaveTheStateAsSearched) {
  const Quad quad = caves_test::square(300.0, 250.0, 70.0, 0.25);
  int compared = 0;
  for (int seed = 0; seed < 4; ++seed) {
    DetectorParams p = whitelisted(0, true);
    p.low_contrast_frames = 8;
    p.roi_tracking = true;
    TagDetectorCore told(p), searched(p);
    const cv::Mat tag = faint(0, quad, 5.0, 2.0, 3.0, seed);
    for (int frame = 0; frame < 40; ++frame) {
      const bool shown = frame >= 17 && frame < 30;  // the tag from frame 17 to 29
      cv::Mat image = tag.clone();
      if (!shown) {
        image = caves_test::blank(130);
        caves_test::add_noise(image, 3.0, 400 + 50 * seed + frame);
      }
      const auto told_found = told.detect(caves_test::view(image), !shown);
      const auto& found = searched.detect(caves_test::view(image));
      if (!shown) {
        EXPECT_EQ(told.stats().whole_stages, 0) << "seed " << seed << ", frame " << frame;
        EXPECT_GE(searched.stats().whole_stages, 1) << "seed " << seed << ", frame " << frame;
        EXPECT_EQ(told.stats().in_turn, searched.stats().in_turn) << "frame " << frame;
      }
      ASSERT_TRUE(same_corners(told_found, found)) << "seed " << seed << ", frame " << frame;
      compared += static_cast<int>(found.size());
    }
  }
  EXPECT_GE(compared, 4 * 8);  // the tag was found in most of its frames, by both alike
}

// The mean of frames holds a tag for a few frames after it has gone from view: a frame told
// wanted_out_of_view skips the mean's searches only once no frame in the mean showed the tag.
TEST(Lost, TheMeanIsSearchedWhileAFrameInItShowedTheTag) {
  const Quad quad = caves_test::square(300.0, 250.0, 70.0, 0.25);
  constexpr double kLevels = 2.5;
  int held = 0;  // tag-free frames in which the mean still gave the tag
  for (int seed = 0; seed < 4; ++seed) {
    DetectorParams p = whitelisted(0, true);
    p.low_contrast_frames = 8;
    TagDetectorCore told(p), searched(p);
    for (int frame = 0; frame < 36; ++frame) {
      const bool shown = frame >= 12 && frame < 24;
      cv::Mat image;
      if (shown) {
        image = faint(0, quad, kLevels, 2.0, 3.0, 1000 * seed + frame);
      } else {
        image = caves_test::blank(130);
        caves_test::add_noise(image, 3.0, 500 + 50 * seed + frame);
      }
      const auto told_found = told.detect(caves_test::view(image), !shown);
      const auto& found = searched.detect(caves_test::view(image));
      ASSERT_TRUE(same_corners(told_found, found)) << "seed " << seed << ", frame " << frame;
      held += !shown && !found.empty();
    }
  }
  EXPECT_GE(held, 1);
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
