// bench_detector: milliseconds per frame of the detector core (no ROS), written as JSON.
//
// Sequences: a rendered 640x480 tag36h11 moving and turning over a shaded, noisy background
// (300 frames), and the three real photographs (799x533, every frame the same photo, so ROI
// tracking follows their many tags). Configurations: full frame vs ROI tracking, decimate 1 and
// 2, 1 and 2 threads. Reports median and p99 wall ms per frame, CPU ms per frame, the share of one
// core at 30 Hz, and the recall (of the rendered tag; of the photographs' 47 reference tags).
//   bench_detector OUT.json [SHARED_DIR]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "caves_vision/tag_detector_core.hpp"
#include "render.hpp"

namespace {

using caves_vision::DetectorParams;
using caves_vision::TagDetectorCore;

std::vector<cv::Mat> rendered_sequence(int frames) {
  std::vector<cv::Mat> out;
  cv::Mat shading(480, 640, CV_8UC1);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x)
      shading.at<uint8_t>(y, x) = static_cast<uint8_t>(90 + 60 * std::sin(x / 90.0) * std::cos(y / 70.0));
  for (int i = 0; i < frames; ++i) {
    cv::Mat image = shading.clone();
    cv::Mat texture(480, 640, CV_8UC1);
    cv::RNG(i).fill(texture, cv::RNG::UNIFORM, 0, 60);
    cv::GaussianBlur(texture, texture, cv::Size(0, 0), 2.0);
    image += texture;
    const double t = i / 30.0;
    caves_test::draw_tag(image, 1, caves_test::square(320 + 200 * std::sin(0.4 * t),
                                                      240 + 140 * std::sin(0.55 * t + 1.0),
                                                      110 + 50 * std::sin(0.3 * t), 0.7 * t));
    caves_test::add_noise(image, 3.0, 1000 + i);
    out.push_back(image);
  }
  return out;
}

double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(std::floor(p * (v.size() - 1) + 0.5)))];
}

struct Result {
  std::string sequence, mode;
  double decimate;
  int threads, min_white_black_diff;
  double median_ms, p99_ms, cpu_ms, recall;
};

// `expected[i]`: tags in frame i (the recall counts at most that many per frame).
Result run(const std::string& sequence, const std::vector<cv::Mat>& frames,
           const std::vector<int>& expected, bool roi, double decimate, int threads,
           int min_white_black_diff) {
  DetectorParams p;
  p.roi_tracking = roi;
  p.decimate = decimate;
  p.threads = threads;
  p.min_white_black_diff = min_white_black_diff;
  TagDetectorCore core(p);
  std::vector<double> ms;
  int found = 0, total = 0;
  const double cpu0 = cpu_seconds();
  for (int pass = 0; pass < 2; ++pass) {  // pass 0 warms up
    for (size_t i = 0; i < frames.size(); ++i) {
      const cv::Mat& f = frames[i];
      const auto t0 = std::chrono::steady_clock::now();
      const auto& ds = core.detect({f.data, f.cols, f.rows, static_cast<int>(f.step)});
      const auto t1 = std::chrono::steady_clock::now();
      if (pass == 1) {
        ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        found += std::min<int>(ds.size(), expected[i]);
        total += expected[i];
      }
    }
  }
  const double cpu_ms = (cpu_seconds() - cpu0) * 1e3 / (2.0 * frames.size());
  return {sequence, roi ? "roi" : "full", decimate, threads, min_white_black_diff, percentile(ms, 0.5),
          percentile(ms, 0.99), cpu_ms,
          static_cast<double>(found) / total};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: bench_detector OUT.json [TEST_DIR]  (TEST_DIR/data/apriltag-upstream; "
                 "default: tests)\n";
    return 2;
  }
  const std::string tests = argc > 2 ? argv[2] : "tests";
  const std::vector<cv::Mat> rendered = rendered_sequence(300);
  const std::vector<int> one_tag(rendered.size(), 1);
  std::vector<cv::Mat> photos;
  std::vector<int> photo_tags;
  for (const char* name : {"33369213973_9d9bb4cc96_c", "34085369442_304b6bafd9_c",
                           "34139872896_defdb2f8d9_c"}) {
    cv::Mat photo = cv::imread(tests + "/data/apriltag-upstream/" + name + ".jpg",
                               cv::IMREAD_GRAYSCALE);
    if (photo.empty()) {
      std::cerr << "bench_detector: cannot read the photographs under " << tests << "\n";
      return 1;
    }
    std::ifstream reference(tests + "/data/apriltag-upstream/" + name + ".txt");
    int tags = 0;
    for (std::string line; std::getline(reference, line);) tags += !line.empty();
    for (int i = 0; i < 30; ++i) {
      photos.push_back(photo);
      photo_tags.push_back(tags);
    }
  }
  std::vector<Result> results;
  // min_white_black_diff: libapriltag's default 5, and config/detector.yaml's 25
  for (int wb : {5, 25})
    for (bool roi : {false, true})
      for (double decimate : {1.0, 2.0})
        for (int threads : {1, 2}) {
          results.push_back(run("rendered_640x480", rendered, one_tag, roi, decimate, threads, wb));
          results.push_back(run("photographs_799x533", photos, photo_tags, roi, decimate, threads, wb));
        }
  std::ofstream out(argv[1]);
  out << "{\"benchmark\": \"caves_vision core, ms per frame\", \"results\": [\n";
  std::cout << std::left << std::setw(22) << "sequence" << std::setw(6) << "mode" << std::setw(5)
            << "dec" << std::setw(4) << "thr" << std::setw(4) << "wb" << std::setw(10) << "median" << std::setw(10)
            << "p99" << std::setw(10) << "cpu_ms" << std::setw(10) << "core@30Hz"
            << "recall\n";
  for (size_t i = 0; i < results.size(); ++i) {
    const Result& r = results[i];
    const double share = r.cpu_ms * 30.0 / 1000.0;
    out << "  {\"sequence\": \"" << r.sequence << "\", \"mode\": \"" << r.mode
        << "\", \"decimate\": " << r.decimate << ", \"threads\": " << r.threads
        << ", \"min_white_black_diff\": " << r.min_white_black_diff
        << ", \"median_ms\": " << r.median_ms << ", \"p99_ms\": " << r.p99_ms
        << ", \"cpu_ms_per_frame\": " << r.cpu_ms << ", \"core_share_at_30hz\": " << share
        << ", \"recall\": " << r.recall << "}" << (i + 1 < results.size() ? "," : "") << "\n";
    std::cout << std::fixed << std::setprecision(2) << std::setw(22) << r.sequence << std::setw(6)
              << r.mode << std::setw(5) << r.decimate << std::setw(4) << r.threads << std::setw(4)
              << r.min_white_black_diff << std::setw(10)
              << r.median_ms << std::setw(10) << r.p99_ms << std::setw(10) << r.cpu_ms
              << std::setw(10) << share << r.recall << "\n";
  }
  out << "]}\n";
  return 0;
}
