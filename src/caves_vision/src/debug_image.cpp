#include "caves_vision/debug_image.hpp"

#include <string>

#include <opencv2/imgproc.hpp>

namespace caves_vision {

void draw_debug_image(const cv::Mat& gray, const std::vector<Detection>& detections, cv::Mat& out) {
  cv::cvtColor(gray, out, cv::COLOR_GRAY2BGR);
  const double cx = (gray.cols - 1) / 2.0, cy = (gray.rows - 1) / 2.0;
  if (!detections.empty()) {
    const Detection& d = detections.front();
    const double l = d.side_px / 2.0;
    cv::rectangle(out, cv::Point2d(cx - l, cy - l), cv::Point2d(cx + l, cy + l),
                  cv::Scalar(0, 200, 0), 2);
    const double ex = gray.cols / 2.0 - d.diagonal_px, ey = gray.rows / 2.0 - d.diagonal_px;
    if (ex > 0 && ey > 0) {
      cv::rectangle(out, cv::Point2d(cx - ex, cy - ey), cv::Point2d(cx + ex, cy + ey),
                    cv::Scalar(0, 140, 255), 2);
    }
  }
  cv::drawMarker(out, cv::Point2d(cx, cy), cv::Scalar(255, 255, 255), cv::MARKER_CROSS, 12, 1);
  for (const Detection& d : detections) {
    for (int k = 0; k < 4; ++k) {
      const Point& p = d.corners[k];
      const Point& q = d.corners[(k + 1) % 4];
      cv::line(out, cv::Point2d(p.x, p.y), cv::Point2d(q.x, q.y),
               k == 0 ? cv::Scalar(0, 0, 255) : cv::Scalar(255, 0, 0), 2);
    }
    cv::circle(out, cv::Point2d(d.centre.x, d.centre.y), 4, cv::Scalar(0, 0, 255), cv::FILLED);
    cv::putText(out, std::to_string(d.id), cv::Point2d(d.centre.x + 6, d.centre.y - 6),
                cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 255, 255), 2);
  }
}

}  // namespace caves_vision
