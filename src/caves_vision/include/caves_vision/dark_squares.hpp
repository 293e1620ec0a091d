// Where a tag's black square may be, without libapriltag's quads (docs/vision.md, "Murky water:
// acquisition by the code").
//
// In murky water libapriltag's segmentation (edge pixels clustered where neighbouring greys
// differ by min_white_black_diff) finds no quad on a tag whose code its cells still carry. A
// black square is a region darker than its surroundings over its whole area, and an area
// integrates the noise away: smoothed, and compared with the mean over a box about twice its
// side, it stands out as one dark blob long after its edges sink into the noise. Each such blob
// whose convex hull is close to a quadrilateral is a candidate; whether it is the tag is for the
// code check (code_check.hpp) to say.
#pragma once

#include <array>
#include <vector>

#include <opencv2/core.hpp>

namespace caves_vision {

// smoothed: the frame (CV_32F) smoothed by a Gaussian of smoothing_px; noise: the frame's noise
// sigma before that (noise_sigma()). Returns the candidates' four corners (x y pairs,
// pixel-centre coordinates, in the hull's order), none closer than 2 px to another at every
// corner.
std::vector<std::array<double, 8>> dark_squares(const cv::Mat& smoothed, double smoothing_px,
                                                double noise);

}  // namespace caves_vision
