// The detector's debug image: tag outline, centre and the three zones of eq:elastic_image.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "caves_vision/tag_detector_core.hpp"

namespace caves_vision {

// Draws on a bgr8 copy of `gray`: each tag's outline (a->b edge highlighted), centre and id; and,
// with the first tag's adaptive l_bar and h_bar, the safe box (|d| < l_bar/2 per axis, green) and
// the elastic box (|d| < N/2 - h_bar, orange); outside it is the danger area (docs/tether_law.md).
void draw_debug_image(const cv::Mat& gray, const std::vector<Detection>& detections, cv::Mat& out);

}  // namespace caves_vision
