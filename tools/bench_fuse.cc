// Benchmark: the fusion pipeline of `rigcal fuse` per frame (rectify the pair, StereoSGBM, register
// the depth map, fuse; no reading or writing), on the default rig's simulated board frames, at the
// rectified size of the calibration and at 640x400 (the rectification's P scaled), frames in
// parallel on 1 and 2 threads, each thread reusing its buffers, and the streaming path of `rigcal
// fuse` (the frames read from PNG files ahead of the work, two workers; no writing). Prints frames
// per second and where a frame's time goes. Not a test.
//
// usage: bench_fuse [MIN_FRAMES] (from the repository's root)
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/dataset.h"
#include "io/ordered_stream.h"
#include "io/parallel.h"
#include "io/rectification.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "solver/apply/apply.h"
#include "solver/apply/fuse.h"

using namespace rigcal;

namespace {

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The rectification at another output size: P1, P2 scaled (R unchanged), the baseline kept.
Rectification Scaled(const Rectification& r, cv::Size size) {
  Rectification s = r;
  const double sx = static_cast<double>(size.width) / r.size.width, sy = static_cast<double>(size.height) / r.size.height;
  s.P1 = r.P1.clone(), s.P2 = r.P2.clone();
  for (cv::Mat* P : {&s.P1, &s.P2}) P->row(0) *= sx, P->row(1) *= sy;
  s.size = size;
  return s;
}

struct Frame {
  cv::Mat left, right;
  cv::Mat1w depth;
};

// A frame's three files, as `rigcal fuse` reads them.
struct Files {
  std::string left, right, depth;
};

// The streaming path of `rigcal fuse` (io/ordered_stream.h) without its writing: the files read
// and decoded ahead on one thread, fused on two workers with their own buffers. Frames per second.
double Streamed(const FusionPipeline& pipeline, const std::vector<Files>& files, int n) {
  struct Slot {
    ImageReadBuffer lb, rb, db;
    cv::Mat left, right;
    cv::Mat1w raw;
    FusedFrame out;
  };
  std::vector<Slot> slots(4);
  std::vector<FusionWorkspace> workspaces(2);
  const auto t0 = std::chrono::steady_clock::now();
  const int failed = RunOrderedStream<Slot>(
      n, 2, &slots,
      [&](int i, Slot& s) {
        const Files& f = files[static_cast<size_t>(i) % files.size()];
        ReadGreyImage(f.left, &s.lb, &s.left);
        ReadGreyImage(f.right, &s.rb, &s.right);
        ReadDepthMap(f.depth, &s.db, &s.raw);
      },
      [&](int, Slot& s, int w) { pipeline.Run(s.left, s.right, s.raw, &workspaces[static_cast<size_t>(w)], &s.out); },
      [](int, Slot&) {}, [](int i, const std::string& what) { std::cerr << "frame " << i << ": " << what << "\n"; });
  if (failed > 0) throw std::runtime_error("streaming: frames failed");
  return n / Since(t0);
}

void Bench(const SimulatedDataset& sim, const std::vector<Frame>& frames, const std::vector<Files>& files, const Rectification& rect,
           int num_disparities, int min_frames) {
  StereoOptions so;
  so.num_disparities = num_disparities;
  const double noise = sim.scenario.depth.noise_mm_at_1m > 0 ? sim.scenario.depth.noise_mm_at_1m : 1.0;
  // The pipeline `rigcal fuse` runs, timed as a whole; its stages timed apart once more below.
  const FusionPipeline pipeline(sim.truth, rect, RegistrationOptions(), so, FusionOptions(), noise);
  cv::Mat lm1, lm2, rm1, rm2;
  RectificationMaps(sim.truth.cameras.at("left"), rect.R1, rect.P1, rect.size, &lm1, &lm2);
  RectificationMaps(sim.truth.cameras.at("right"), rect.R2, rect.P2, rect.size, &rm1, &rm2);
  const DepthRegistration reg(sim.truth, rect);
  double stage[4] = {0, 0, 0, 0};  // rectify, stereo, register, fuse: seconds on one thread
  auto staged = [&](const Frame& f) {
    thread_local cv::Mat lr, rr;
    thread_local cv::Mat1f z;
    auto t = std::chrono::steady_clock::now();
    cv::remap(f.left, lr, lm1, lm2, cv::INTER_LINEAR);
    cv::remap(f.right, rr, rm1, rm2, cv::INTER_LINEAR);
    stage[0] += Since(t), t = std::chrono::steady_clock::now();
    const StereoDisparity st = MatchStereo(lr, rr, so);
    stage[1] += Since(t), t = std::chrono::steady_clock::now();
    reg.Register(f.depth, &z);
    stage[2] += Since(t), t = std::chrono::steady_clock::now();
    cv::Mat1f ss;
    const cv::Mat1f sensor = SensorDisparity(z, rect.FocalPx(), rect.BaselineMm(), noise, &ss);
    FuseDisparities(st.disparity, st.sigma, sensor, ss, FusionOptions());
    stage[3] += Since(t);
  };
  const int n = std::max(min_frames, static_cast<int>(frames.size()));
  for (int i = 0; i < n; ++i) staged(frames[static_cast<size_t>(i) % frames.size()]);
  double fps[2];
  for (int threads : {1, 2}) {
    const auto t0 = std::chrono::steady_clock::now();
    ParallelFor(n, [&](int i) {
      thread_local FusionWorkspace w;
      thread_local FusedFrame out;
      const Frame& f = frames[static_cast<size_t>(i) % frames.size()];
      pipeline.Run(f.left, f.right, f.depth, &w, &out);
    }, threads);
    fps[threads - 1] = n / Since(t0);
  }
  const double streamed = Streamed(pipeline, files, n);
  // The yardstick: OpenCV's StereoSGBM alone on the same rectified pairs, the same settings.
  std::vector<std::pair<cv::Mat, cv::Mat>> rectified;
  for (const Frame& f : frames) {
    cv::Mat lr, rr;
    cv::remap(f.left, lr, lm1, lm2, cv::INTER_LINEAR);
    cv::remap(f.right, rr, rm1, rm2, cv::INTER_LINEAR);
    rectified.emplace_back(lr, rr);
  }
  double sgbm_fps[2];
  for (int threads : {1, 2}) {
    const auto t0 = std::chrono::steady_clock::now();
    ParallelFor(n, [&](int i) {
      thread_local cv::Mat disp;
      const auto& p = rectified[static_cast<size_t>(i) % rectified.size()];
      so.Matcher(rect.size.width)->compute(p.first, p.second, disp);
    }, threads);
    sgbm_fps[threads - 1] = n / Since(t0);
  }
  const double total = stage[0] + stage[1] + stage[2] + stage[3];
  std::cout << std::fixed << std::setprecision(1) << rect.size.width << "x" << rect.size.height << ", " << so.DisparitiesFor(rect.size.width)
            << " disparities: the pipeline " << fps[0] << " fps on 1 thread, " << fps[1] << " on 2, streamed from PNG files " << streamed
            << " (OpenCV's StereoSGBM alone " << sgbm_fps[0] << ", " << sgbm_fps[1] << "); per frame on 1 thread " << 1e3 * total / n << " ms: rectify " << 1e3 * stage[0] / n
            << ", matching and its sigma " << 1e3 * stage[1] / n << ", register " << 1e3 * stage[2] / n << ", fuse " << 1e3 * stage[3] / n << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  const int min_frames = argc > 1 ? std::atoi(argv[1]) : 40;
  try {
    Scenario sc = ReadScenario("datasets/scenarios/default.yaml");
    sc.level = SimulationLevel::kImage;
    sc.board_frames.count = 6;
    sc.wall_frames.count = 0;
    const SimulatedDataset sim = Simulate(sc, 1);
    std::vector<Frame> frames;
    for (const auto& [stem, depth] : sim.images.at("depth"))
      if (sim.images.at("left").count(stem) && sim.images.at("right").count(stem))
        frames.push_back({sim.images.at("left").at(stem), sim.images.at("right").at(stem), depth});
    if (frames.empty()) throw std::runtime_error("no frame has left, right and depth images");
    const Rectification rect = ComputeRectification(sim.truth);
    // The frames as files, for the streaming path: PNG as `rigcal simulate` writes them.
    const std::string dir = (std::filesystem::temp_directory_path() / ("bench_fuse." + std::to_string(::getpid()))).string();
    std::filesystem::create_directories(dir);
    std::vector<Files> files;
    for (size_t i = 0; i < frames.size(); ++i) {
      const std::string p = dir + "/" + std::to_string(i);
      files.push_back({p + "_left.png", p + "_right.png", p + "_depth.png"});
      cv::imwrite(files.back().left, frames[i].left), cv::imwrite(files.back().right, frames[i].right), cv::imwrite(files.back().depth, frames[i].depth);
    }
    cv::setNumThreads(1);  // frames run in parallel; no nested OpenCV threads
    std::cout << "machine: " << WorkerThreads(0) << " cores; " << frames.size() << " frames of the default rig, each configuration "
              << std::max(min_frames, static_cast<int>(frames.size())) << " frames\n";
    Bench(sim, frames, files, rect, 0, min_frames);
    Bench(sim, frames, files, Scaled(rect, cv::Size(640, 400)), 64, min_frames);
    std::filesystem::remove_all(dir);
  } catch (const std::exception& e) {
    std::cerr << "bench_fuse: " << e.what() << " (run from the repository's root)\n";
    return 1;
  }
  return 0;
}
