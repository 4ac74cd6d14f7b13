// Benchmark: detector accuracy and speed on a simulated image-level dataset (ground truth needed).
// Prints, per camera and detector, how many boards were found and the RMS / max error against the
// true projections, and the time per image.
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>

#include "io/dataset.h"
#include "io/detect.h"
#include "io/parallel.h"
#include "io/simulate.h"
#include "residuals/rigid.h"

using namespace rigcal;

int Run(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: bench_detect SIMULATED_DATASET\n";
    return 2;
  }
  const Dataset ds = LoadDataset(argv[1]);
  const GroundTruth gt = ReadGroundTruth(std::string(argv[1]) + "/ground_truth.yaml");
  std::cout << "camera  detector              found/visible  rms_px  max_px  ms/image\n";
  for (const auto& [cam_name, spec] : ds.spec.cameras) {
    const SensorFrames* frames = ds.Sensor(cam_name);
    if (!frames) continue;
    const Camera& cam = gt.calib.cameras.at(cam_name);
    const Eigen::Matrix4d T_cam_left = gt.calib.CameraFromLeft(cam_name);
    for (int variant = 0; variant < 3; ++variant) {
      const Detector det = variant == 2 ? Detector::kClassic : Detector::kSectorBased;
      const bool refine = variant != 0;
      const std::string label = std::string(DetectorName(det)) + (refine ? "+cornerSubPix" : "");
      std::vector<std::string> stems(gt.board_stems);
      std::vector<double> sq(stems.size(), 0), mx(stems.size(), 0);
      std::vector<int> found(stems.size(), 0), visible(stems.size(), 0), count(stems.size(), 0);
      const auto t0 = std::chrono::steady_clock::now();
      ParallelFor(static_cast<int>(stems.size()), [&](int f) {
        auto it = frames->files.find(stems[f]);
        if (it == frames->files.end()) return;
        const Eigen::Matrix4d T = T_cam_left * gt.board_poses[f];
        std::vector<Eigen::Vector2d> truth;
        bool all_in = true;
        for (const auto& p : ds.spec.board.Corners()) {
          Eigen::Vector2d px;
          if (!cam.Project(ApplyTransform(T, p), &px) || !cam.InImage(px, 5)) all_in = false;
          truth.push_back(px);
        }
        DetectOptions o;
        o.detector = det;
        o.refine = refine;
        const Detection d = DetectChessboard(ReadGreyImage(it->second), ds.spec.board, o);
        visible[f] = all_in;
        if (!d.found) return;
        found[f] = 1;
        for (size_t i = 0; i < truth.size(); ++i) {
          const double e = (d.points[i] - truth[i]).norm();
          sq[f] += e * e;
          mx[f] = std::max(mx[f], e);
          count[f]++;
        }
      });
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / stems.size() * WorkerThreads();  // per image on one core
      double s = 0, m = 0;
      int n = 0, nf = 0, nv = 0;
      for (size_t f = 0; f < stems.size(); ++f) s += sq[f], m = std::max(m, mx[f]), n += count[f], nf += found[f], nv += visible[f];
      std::cout << std::left << std::setw(8) << cam_name << std::setw(22) << label << std::setw(15)
                << (std::to_string(nf) + "/" + std::to_string(nv)) << std::fixed
                << std::setprecision(4) << std::setw(8) << (n ? std::sqrt(s / n) : NAN) << std::setw(8) << m
                << std::setprecision(1) << ms << "\n";
    }
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "bench_detect: " << e.what() << "\n";
    return 1;
  }
}
