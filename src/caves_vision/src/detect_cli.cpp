// caves_detect: the detector core on image files, one JSON object per detection per line
// (`./caves detect` at the repo root).
#include <cstdio>
#include <cstring>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>

#include "caves_vision/tag_detector_core.hpp"

namespace {

const char* kUsage =
    "usage: caves detect [--config DETECTOR.yaml] [--param KEY=VALUE]... [--family F]\n"
    "                    [--decimate D] [--min-white-black-diff N]\n"
    "                    [--refine-edges | --no-refine-edges] [--track] IMAGE...\n"
    "--config: the robots' detector exactly (config/detector.yaml, all its stages); --param: one\n"
    "of its keys; without them the core's defaults (decimate 2, min-white-black-diff 5, the\n"
    "low-contrast stage on). --track: the images are one video (tracking and the mean of\n"
    "frames carry over); otherwise each image is searched on its own.\n"
    "Prints one JSON object per detection per line: image, id, corners (a, b, c, d as [x, y],\n"
    "pixel-centre coordinates), centre, side_px, diagonal_px, yaw_rad, decision_margin, hamming.\n";

std::string json_string(const std::string& s) {
  std::ostringstream out;
  out << '"';
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out << '\\' << c;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out << buf;
    } else {
      out << c;
    }
  }
  out << '"';
  return out.str();
}

double number(const std::string& name, const std::string& v) {
  size_t used = 0;
  double out = 0.0;
  try {
    out = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != v.size()) throw std::invalid_argument(name + ": not a number: " + v);
  return out;
}

std::string point(const caves_vision::Point& p) {
  std::ostringstream out;
  out.precision(10);
  out << '[' << p.x << ", " << p.y << ']';
  return out.str();
}

}  // namespace

int main(int argc, char** argv) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);  // we report errors
  caves_vision::DetectorParams params;
  bool track = false;
  std::vector<std::string> images;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(std::string(name) + " needs a value");
      return argv[++i];
    };
    try {
      if (arg == "-h" || arg == "--help") {
        std::cout << kUsage;
        return 0;
      } else if (arg == "--param") {
        const std::string pair = value("--param");
        const size_t eq = pair.find('=');
        if (eq == std::string::npos) throw std::invalid_argument("--param needs KEY=VALUE");
        const std::string error = caves_vision::set_param(params, pair.substr(0, eq),
                                                          pair.substr(eq + 1));
        if (!error.empty()) throw std::invalid_argument(error);
      } else if (arg == "--track") {
        track = true;
      } else if (arg == "--family") {
        params.family = value("--family");
      } else if (arg == "--decimate") {
        params.decimate = number(arg, value("--decimate"));
      } else if (arg == "--min-white-black-diff") {
        const double v = number(arg, value("--min-white-black-diff"));
        if (v != static_cast<int>(v)) throw std::invalid_argument(arg + ": not an integer");
        params.min_white_black_diff = static_cast<int>(v);
      } else if (arg == "--refine-edges") {
        params.refine_edges = true;
      } else if (arg == "--no-refine-edges") {
        params.refine_edges = false;
      } else if (arg.rfind("--", 0) == 0) {
        throw std::invalid_argument("unknown option " + arg);
      } else {
        images.push_back(arg);
      }
    } catch (const std::exception& e) {
      std::cerr << "caves detect: " << e.what() << "\n" << kUsage;
      return 2;
    }
  }
  if (images.empty()) {
    std::cerr << "caves detect: no image given\n" << kUsage;
    return 2;
  }
  const std::string error = caves_vision::validate(params);
  if (!error.empty()) {
    std::cerr << "caves detect: invalid --" << error << "\n";
    return 2;
  }
  caves_vision::TagDetectorCore core(params);
  int status = 0;
  for (const auto& path : images) {
    if (!track) core.reset_tracking();
    const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
    if (image.empty()) {
      std::cerr << "caves detect: cannot read image " << path << "\n";
      status = 1;
      continue;
    }
    const auto& detections =
        core.detect({image.data, image.cols, image.rows, static_cast<int>(image.step)});
    if (core.stats().too_small) {
      std::cerr << "caves detect: " << path << ": " << image.cols << "x" << image.rows
                << " is too small to hold a tag at decimate " << params.decimate
                << ": not searched\n";
    }
    for (const auto& d : detections) {
      std::ostringstream line;
      line.precision(10);
      line << "{\"image\": " << json_string(path) << ", \"id\": " << d.id << ", \"corners\": ["
           << point(d.corners[0]) << ", " << point(d.corners[1]) << ", " << point(d.corners[2])
           << ", " << point(d.corners[3]) << "], \"centre\": " << point(d.centre)
           << ", \"side_px\": " << d.side_px << ", \"diagonal_px\": " << d.diagonal_px
           << ", \"yaw_rad\": " << d.yaw_rad << ", \"decision_margin\": " << d.decision_margin
           << ", \"hamming\": " << d.hamming << "}";
      std::cout << line.str() << "\n";
    }
  }
  return status;
}
