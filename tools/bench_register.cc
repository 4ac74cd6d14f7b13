// Benchmark: depth registration into the rectified left view, rigcal's surface resampling against
// cv::rgbd::registerDepth (opencv_contrib's rgbd module) doing the same job (corrected depth, IR
// intrinsics with the shift folded into the principal point, T_rect_ir, P1's camera matrix).
// Prints frames per second on 1 and 2 threads (frames in parallel) and both results' agreement with
// the true depth the rectified left camera sees. Not a test.
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>

#include <opencv2/core/utility.hpp>
#include <opencv2/rgbd/depth.hpp>

#include "io/parallel.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "solver/apply/apply.h"
#include "solver/evaluate/compare.h"

using namespace rigcal;

namespace {

struct Method {
  std::string name;
  std::function<cv::Mat1f(const cv::Mat1w&)> run;  // raw depth -> registered mm
};

cv::Mat1f OpenCvRegister(const RigCalibration& rig, const Rectification& rect, const cv::Mat1w& raw, bool dilation) {
  const Camera& ir = rig.cameras.at("ir");
  // Depth pixel (u, v) sees IR pixel (u + shift_u, v + shift_v): the depth image's own principal point.
  const cv::Matx33d K_depth(ir.fx(), 0, ir.cx() - rig.depth->shift_u_px, 0, ir.fy(), ir.cy() - rig.depth->shift_v_px, 0, 0, 1);
  const cv::Mat K_rect = rect.P1(cv::Rect(0, 0, 3, 3)).clone();
  Eigen::Matrix4d T = rect.RectFromLeft() * *rig.T_left_ir;
  cv::Matx44d Rt;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) Rt(r, c) = T(r, c) * (c == 3 && r < 3 ? 1e-3 : 1.0);  // metres for 16-bit mm input
  const cv::Mat1w corrected = CorrectDepthMap(*rig.depth, raw).depth;
  thread_local cv::Mat out;  // reused across frames, as a streaming caller would
  cv::rgbd::registerDepth(K_depth, K_rect, cv::Mat::zeros(1, 5, CV_64F), Rt, corrected, rect.size, out, dilation);
  cv::Mat1f mm;
  out.convertTo(mm, CV_32F);  // CorrectDepthMap writes millimetres
  return mm;
}

void Bench(const std::string& scenario_name, int min_frames) {
  const Scenario sc = ReadScenario("datasets/scenarios/" + scenario_name + ".yaml");
  SimulateOptions so;
  so.view_truth = true;
  const SimulatedDataset sim = Simulate(sc, 1, so);
  const Rectification& rect = *sim.truth_rectification;
  std::vector<std::string> stems;
  std::vector<const cv::Mat1w*> maps;
  for (const char* kind : {"depth", "wall"})
    for (const auto& [stem, m] : sim.images.at(kind)) {
      stems.push_back(stem);
      maps.push_back(reinterpret_cast<const cv::Mat1w*>(&m));
    }
  const DepthRegistration reg(sim.truth, rect);
  const double scale = rect.FocalPx() / sim.truth.cameras.at("ir").fx();
  const int radius = std::max(2, static_cast<int>(std::ceil((sc.depth.edge_dropout_px + 2) * scale)));
  std::vector<Method> methods = {
      {"rigcal register", [&](const cv::Mat1w& m) {
         thread_local cv::Mat1f out;  // reused across frames, as a streaming caller would
         reg.Register(m, &out);
         return out;
       }},
      {"cv::rgbd::registerDepth", [&](const cv::Mat1w& m) { return OpenCvRegister(sim.truth, rect, m, false); }},
      {"cv::rgbd::registerDepth +dilation", [&](const cv::Mat1w& m) { return OpenCvRegister(sim.truth, rect, m, true); }},
  };
  std::cout << "\n" << scenario_name << ": " << maps.size() << " depth maps 640x480 into " << rect.size.width << "x"
            << rect.size.height << " (rectified f " << std::fixed << std::setprecision(1) << rect.FocalPx() << " px, "
            << "IR f " << sim.truth.cameras.at("ir").fx() << " px), checked pixels at least " << radius << " px from edges\n";
  std::cout << std::left << std::setw(36) << "method" << std::right << std::setw(12) << "fps 1 core" << std::setw(12) << "fps 2 cores"
            << std::setw(10) << "filled" << std::setw(14) << "err std [mm]" << std::setw(14) << "std / noise" << std::setw(10)
            << "stray" << "\n";
  cv::setNumThreads(1);  // frames run in parallel; no nested OpenCV threads
  for (const Method& m : methods) {
    double fps[2];
    for (int threads : {1, 2}) {
      const int n = std::max(min_frames, static_cast<int>(maps.size()));
      const auto t0 = std::chrono::steady_clock::now();
      ParallelFor(n, [&](int i) { m.run(*maps[i % maps.size()]); }, threads);
      fps[threads - 1] = n / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    long pixels = 0, stray = 0, filled_total = 0;
    double filled = 0, sq = 0, q2 = 0;
    for (size_t i = 0; i < maps.size(); ++i) {
      const RegisteredDepthAgreement a =
          CompareRegisteredDepth(m.run(*maps[i]), sim.view_truth.at("rectified_left").at(stems[i]), sc.depth, sc.rig.depth->measurement.unit_mm, radius);
      if (a.pixels == 0) continue;
      const double f = a.filled * a.pixels;
      pixels += a.pixels, filled += f, stray += a.stray, filled_total += a.filled_total;
      if (f > 1) sq += (a.error_std_mm * a.error_std_mm + a.error_mean_mm * a.error_mean_mm) * f, q2 += a.normalised_std * a.normalised_std * f;
    }
    std::cout << std::left << std::setw(36) << m.name << std::right << std::setprecision(1) << std::setw(12) << fps[0] << std::setw(12)
              << fps[1] << std::setprecision(4) << std::setw(10) << filled / pixels << std::setprecision(3) << std::setw(14)
              << std::sqrt(sq / filled) << std::setw(14) << std::sqrt(q2 / filled) << std::setw(10) << stray << "\n";
  }
  std::cout << "(filled: share of pixels where both sensors see the true surface; err: RMS of registered - true there;\n"
               " std / noise: that error over the depth noise at the true Z; stray: filled pixels anywhere further than\n"
               " 5 sigma + 1% from every true depth within 2 px, of "
            << "all filled pixels)\n";
}

}  // namespace

// usage: bench_register [MIN_FRAMES [SCENARIO...]] (from the repository's root)
int main(int argc, char** argv) {
  const int min_frames = argc > 1 ? std::atoi(argv[1]) : 200;
  std::cout << "machine: " << WorkerThreads(0) << " cores; each configuration times at least " << min_frames << " frames\n";
  std::vector<std::string> scenarios(argv + std::min(argc, 2), argv + argc);
  if (scenarios.empty()) scenarios = {"default", "pinhole-rgbd"};
  try {
    for (const auto& s : scenarios) Bench(s, min_frames);
  } catch (const std::exception& e) {
    std::cerr << "bench_register: " << e.what() << " (run from the repository's root)\n";
    return 1;
  }
  return 0;
}
