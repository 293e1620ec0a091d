// When a camera frame was captured (docs/vision.md, "The camera driver").
//
// A frame read from V4L2 may have waited in the driver's queue of buffers (OpenCV requests 4)
// while the reader was busy; stamping it at read time makes a stale frame look fresh, and the
// controller's staleness checks and the bags' pairing by stamp then believe it. OpenCV's V4L2
// backend reports the driver's own timestamp of the buffer as CAP_PROP_POS_MSEC (cap_v4l.cpp,
// CvCaptureCAM_V4L::getProperty: 1000 tv_sec + tv_usec / 1000, and 0 before the first frame);
// uvcvideo takes it from CLOCK_MONOTONIC (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC), std::chrono's
// steady_clock on Linux. The frame's age is then the monotonic clock now minus that stamp.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>

namespace caves_vision {

// The oldest a queued frame can plausibly be: the driver's 4 buffers at 5 Hz (0.8 s), with room.
constexpr double kMaxFrameAgeS = 1.0;

// The age in seconds of a frame whose buffer the driver stamped at `buffer_ms` on the monotonic
// clock, which reads `monotonic_now_s` now; none if the stamp cannot be that clock's (0: no
// stamp yet; in the future; older than kMaxFrameAgeS: another clock, e.g. a driver on the wall
// clock or a video file's position). A stamp up to 1 ms ahead counts as age 0 (the clock is
// read after the buffer was stamped, each rounded).
inline std::optional<double> frame_age_s(double monotonic_now_s, double buffer_ms) {
  if (!std::isfinite(buffer_ms) || !std::isfinite(monotonic_now_s) || !(buffer_ms > 0.0)) {
    return std::nullopt;
  }
  const double age = monotonic_now_s - buffer_ms / 1000.0;
  if (age < -1e-3 || age > kMaxFrameAgeS) return std::nullopt;
  return std::max(0.0, age);
}

}  // namespace caves_vision
