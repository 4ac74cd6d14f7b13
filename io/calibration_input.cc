#include "io/calibration_input.h"

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <set>

#include <glog/logging.h>

#include "io/error.h"
#include "io/parallel.h"
#include "io/simulate.h"

namespace rigcal {

const CornerObservation* CalibrationInput::Find(const std::string& camera, const std::string& stem) const {
  for (const auto& o : corners)
    if (o.camera == camera && o.stem == stem) return &o;
  return nullptr;
}

std::vector<std::string> CalibrationInput::StemsWith(const std::vector<std::string>& cameras) const {
  std::map<std::string, int> count;
  for (const auto& o : corners)
    if (std::find(cameras.begin(), cameras.end(), o.camera) != cameras.end()) count[o.stem]++;
  std::vector<std::string> stems;
  for (const auto& [stem, n] : count)
    if (n == static_cast<int>(cameras.size())) stems.push_back(stem);
  return stems;
}

namespace {

void KeepCompleteBoards(CalibrationInput* in, std::vector<CornerObservation> obs, const std::string& where) {
  for (auto& o : obs) {
    if (!o.Complete(in->spec.board)) {
      in->problems.push_back(where + ": (" + o.camera + ", " + o.stem + ") has " + std::to_string(o.ids.size()) +
                             " of " + std::to_string(in->spec.board.NumCorners()) +
                             " corners; partial boards are left out of the corner steps");
      continue;
    }
    // Complete observations are stored in index order.
    std::vector<Eigen::Vector2d> pts(o.points.size());
    for (size_t i = 0; i < o.ids.size(); ++i) pts[o.ids[i]] = o.points[i];
    o.points = pts;
    for (int i = 0; i < in->spec.board.NumCorners(); ++i) o.ids[i] = i;
    in->corners.push_back(std::move(o));
  }
}

}  // namespace

CalibrationInput InputFromDataset(const Dataset& ds, const InputOptions& options) {
  CalibrationInput in;
  in.spec = ds.spec;
  in.source = ds.root;
  in.problems = ds.problems;
  for (const auto& [name, cam] : ds.spec.cameras) in.image_sizes[name] = ds.ImageSize(name);
  const std::string cache = (std::filesystem::path(ds.root) / "corners.yaml").string();
  if (ds.has_corners_file && options.use_corner_cache) {
    LOG(INFO) << "corners: using " << cache << " (" << ds.corners.size() << " observations)";
    KeepCompleteBoards(&in, ds.corners, cache);
  } else {
    int last = -1;
    DatasetDetection det = DetectDataset(ds, options.detect, options.threads, [&](int done, int total) {
      if (done * 10 / total > last) {
        last = done * 10 / total;
        LOG(INFO) << "detect: " << done << "/" << total << " images";
      }
    });
    in.problems.insert(in.problems.end(), det.problems.begin(), det.problems.end());
    if (options.write_corner_cache) {
      WriteCorners(cache, ds.spec.board, det.corners);
      LOG(INFO) << "corners: detected " << det.corners.size() << " boards in " << det.images << " images, cached in " << cache;
    }
    KeepCompleteBoards(&in, det.corners, cache);
  }
  for (const char* sensor : {"depth", "wall"}) {
    const SensorFrames* s = ds.Sensor(sensor);
    if (!s) continue;
    std::vector<std::pair<std::string, std::string>> files(s->files.begin(), s->files.end());
    std::vector<cv::Mat1w> maps(files.size());
    std::vector<std::string> errors(files.size());
    ParallelFor(static_cast<int>(files.size()), [&](int i) {
      try {
        maps[i] = ReadDepthMap(files[i].second);
      } catch (const Error& e) {
        errors[i] = e.what();
      }
    }, options.threads);
    for (size_t i = 0; i < files.size(); ++i) {
      if (!errors[i].empty()) {
        in.problems.push_back(errors[i] + "; frame skipped");
        continue;
      }
      (std::string(sensor) == "depth" ? in.board_depth : in.wall_depth).emplace_back(files[i].first, maps[i]);
    }
  }
  return in;
}

CalibrationInput InputFromSimulation(const SimulatedDataset& sim, const InputOptions& options) {
  CalibrationInput in;
  in.spec = sim.spec;
  in.source = "simulation " + sim.scenario.name + " seed " + std::to_string(sim.seed);
  for (const auto& [name, cam] : sim.spec.cameras) in.image_sizes[name] = cv::Size(cam.width, cam.height);
  if (sim.scenario.level == SimulationLevel::kObservations) {
    KeepCompleteBoards(&in, sim.corners, in.source);
  } else {
    struct Job {
      std::string camera, stem;
      const cv::Mat* image;
    };
    std::vector<Job> jobs;
    for (const auto& [name, cam] : sim.spec.cameras)
      if (sim.images.count(name))
        for (const auto& [stem, img] : sim.images.at(name)) jobs.push_back({name, stem, &img});
    std::vector<Detection> det(jobs.size());
    ParallelFor(static_cast<int>(jobs.size()), [&](int i) { det[i] = DetectChessboard(*jobs[i].image, sim.spec.board, options.detect); },
                options.threads);
    std::vector<CornerObservation> obs;
    for (size_t i = 0; i < jobs.size(); ++i) {
      if (!det[i].found) {
        in.problems.push_back(jobs[i].camera + "/" + jobs[i].stem + ": " + det[i].problem + "; left out of the corner steps");
        continue;
      }
      CornerObservation o{jobs[i].camera, jobs[i].stem, {}, det[i].points};
      for (int k = 0; k < sim.spec.board.NumCorners(); ++k) o.ids.push_back(k);
      obs.push_back(std::move(o));
    }
    KeepCompleteBoards(&in, obs, in.source);
  }
  if (sim.images.count("depth"))
    for (const auto& [stem, m] : sim.images.at("depth")) in.board_depth.emplace_back(stem, cv::Mat1w(m));
  if (sim.images.count("wall"))
    for (const auto& [stem, m] : sim.images.at("wall")) in.wall_depth.emplace_back(stem, cv::Mat1w(m));
  return in;
}

}  // namespace rigcal
