// A C interface to the detector core for ctypes (caves_vision.detector): the simulator's render
// path and `caves detect` run the robots' detector, all its stages, without ROS.
#include <cstdint>
#include <cstring>
#include <exception>
#include <string>

#include "caves_vision/tag_detector_core.hpp"

namespace {

void copy_error(const std::string& message, char* error, int size) {
  if (!error || size <= 0) return;
  std::strncpy(error, message.c_str(), static_cast<size_t>(size) - 1);
  error[size - 1] = '\0';
}

// Values per detection in caves_detector_detect's output: id, a..d as x y, margin, hamming.
constexpr int kValues = 11;

}  // namespace

extern "C" {

int caves_detector_stride() { return kValues; }

// A detector from `n` (key, value) pairs of config/detector.yaml's names (set_param); NULL and
// the reason in `error` if a pair or the whole is invalid.
void* caves_detector_create(const char* const* keys, const char* const* values, int n,
                            char* error, int error_size) {
  caves_vision::DetectorParams params;
  for (int i = 0; i < n; ++i) {
    const std::string problem = caves_vision::set_param(params, keys[i], values[i]);
    if (!problem.empty()) {
      copy_error(problem, error, error_size);
      return nullptr;
    }
  }
  const std::string problem = caves_vision::validate(params);
  if (!problem.empty()) {
    copy_error(problem, error, error_size);
    return nullptr;
  }
  try {
    return new caves_vision::TagDetectorCore(params);
  } catch (const std::exception& e) {
    copy_error(e.what(), error, error_size);
    return nullptr;
  }
}

void caves_detector_destroy(void* detector) {
  delete static_cast<caves_vision::TagDetectorCore*>(detector);
}

// Whether the last frame was searched whole (not only in tracked windows): 1 or 0.
int caves_detector_full_frame(void* detector) {
  return static_cast<caves_vision::TagDetectorCore*>(detector)->stats().full_frame ? 1 : 0;
}

void caves_detector_reset(void* detector) {
  static_cast<caves_vision::TagDetectorCore*>(detector)->reset_tracking();
}

// Detects in a mono8 image; writes up to `capacity` detections of caves_detector_stride()
// values (id, a..d as x y, decision margin, hamming) and returns how many were found (which
// may exceed capacity). wanted_out_of_view (0 or 1): TagDetectorCore::detect's.
int caves_detector_detect(void* detector, const uint8_t* data, int width, int height, int stride,
                          int wanted_out_of_view, double* out, int capacity) {
  auto* core = static_cast<caves_vision::TagDetectorCore*>(detector);
  const auto& found = core->detect({data, width, height, stride}, wanted_out_of_view != 0);
  const int n = static_cast<int>(found.size());
  for (int i = 0; i < n && i < capacity; ++i) {
    double* row = out + static_cast<size_t>(i) * kValues;
    row[0] = found[i].id;
    for (int k = 0; k < 4; ++k) {
      row[1 + 2 * k] = found[i].corners[k].x;
      row[2 + 2 * k] = found[i].corners[k].y;
    }
    row[9] = found[i].decision_margin;
    row[10] = found[i].hamming;
  }
  return n;
}

}  // extern "C"
