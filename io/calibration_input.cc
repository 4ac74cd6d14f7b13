#include "io/calibration_input.h"

#include "io/progress.h"
#include "io/detect_sphere.h"

#include <algorithm>
#include <sstream>
#include <atomic>
#include <filesystem>
#include <set>

#include <glog/logging.h>

#include "io/board_numbering.h"
#include "io/error.h"
#include "io/parallel.h"
#include "io/progress.h"
#include "io/simulate.h"

namespace rigcal {

std::string DepthMapProblem(const cv::Mat1w& raw, const DepthMeasurement& m) {
  int valid = 0, lo = 65536, hi = -1;
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) {
      const int x = raw(v, u);
      if (!m.IsMeasurement(x)) continue;
      ++valid, lo = std::min(lo, x), hi = std::max(hi, x);
    }
  if (valid == 0)
    return m.invalid == 0 ? "no pixel has a measurement (every value is 0)"
                          : "no pixel has a measurement (every value is the invalid value " + std::to_string(m.invalid) +
                                (m.encoding == DepthEncoding::kDepthMm ? " or 0)" : ")");
  if (lo == hi)
    return "every measured pixel has the same value " + std::to_string(lo) + (lo == 65535 ? " (saturated)" : "") +
           ": a constant map carries no depth";
  return "";
}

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

// Why a complete board's corners cannot be a view of the board ("" when they can): a corner off
// the image by more than 1% of its larger side (noise near the border stays in), or all of them
// within 2 px of each other (OpenCV's calibration then fails inside with
// "fabs(norm_u1) > 0 in InitExtrinsics" or a non-finite RMS).
std::string DegenerateCorners(const std::vector<Eigen::Vector2d>& pts, const cv::Size& image) {
  Eigen::Vector2d lo = pts.front(), hi = pts.front();
  for (const auto& p : pts) {
    if (!p.allFinite()) return "a corner is not finite";
    const double m = std::max(2.0, 0.01 * std::max(image.width, image.height));
    if (image.width > 0 && (p.x() < -m || p.y() < -m || p.x() > image.width + m || p.y() > image.height + m)) {
      std::ostringstream s;
      s << "a corner at (" << p.x() << ", " << p.y() << ") is outside the " << image.width << "x" << image.height << " image";
      return s.str();
    }
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  if ((hi - lo).norm() < 2.0) return "all corners lie within 2 px of each other";
  return "";
}

void KeepCompleteBoards(CalibrationInput* in, std::vector<CornerObservation> obs, const std::string& where) {
  for (auto& o : obs) {
    const auto size = in->image_sizes.find(o.camera);
    const std::string bad = o.points.empty() ? "" : DegenerateCorners(o.points, size == in->image_sizes.end() ? cv::Size() : size->second);
    if (!bad.empty()) {
      in->problems.push_back(where + ": (" + o.camera + ", " + o.stem + "): " + bad + "; left out of the corner steps");
      continue;
    }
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

void CommitCornerCache(const CalibrationInput& in) {
  if (in.pending_cache_path.empty()) return;
  WriteCorners(in.pending_cache_path, in.spec.board, in.pending_cache);
  LOG(INFO) << "corners: " << in.pending_cache.size() << " detected boards cached in " << in.pending_cache_path
            << " (--redetect detects again)";
}

namespace {

// The ball's outline in every camera's image of every sphere frame (io/detect_sphere.h); a frame
// whose ball is not found is named in `problems`.
void DetectBalls(const std::map<std::string, std::map<std::string, cv::Mat>>& images, const std::vector<std::string>& stems,
                 int threads, CalibrationInput* in) {
  struct Job {
    std::string camera, stem;
    const cv::Mat* image;
  };
  std::vector<Job> jobs;
  for (const auto& [name, cam] : in->spec.cameras) {
    auto it = images.find(name);
    if (it == images.end()) continue;
    for (const auto& stem : stems)
      if (it->second.count(stem)) jobs.push_back({name, stem, &it->second.at(stem)});
  }
  std::vector<BallOutline> found(jobs.size());
  ParallelFor(static_cast<int>(jobs.size()), [&](int i) { found[i] = DetectBall(*jobs[i].image); }, threads);
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (!found[i].problem.empty()) {
      in->problems.push_back(jobs[i].camera + "/" + jobs[i].stem + ": " + found[i].problem + "; left out of the sphere steps");
      continue;
    }
    in->spheres.push_back({jobs[i].camera, jobs[i].stem, found[i].points});
  }
}

// A dataset that declares a sphere target but has no spheres.yaml: the stems with a depth map and no
// board in any camera are looked at for a ball in their images.
void DetectBallsInDataset(const Dataset& ds, int threads, CalibrationInput* in) {
  const SensorFrames* depth = ds.Sensor("depth");
  if (!depth) return;
  std::set<std::string> boards;
  for (const auto& c : in->corners) boards.insert(c.stem);
  std::vector<std::string> stems;
  for (const auto& [stem, file] : depth->files)
    if (!boards.count(stem)) stems.push_back(stem);
  std::map<std::string, std::map<std::string, cv::Mat>> images;
  for (const auto& [name, cam] : ds.spec.cameras) {
    const SensorFrames* s = ds.Sensor(name);
    if (!s) continue;
    for (const auto& stem : stems)
      if (s->files.count(stem)) {
        try {
          images[name][stem] = ReadGreyImage(s->files.at(stem));
        } catch (const Error& e) {
          in->problems.push_back(std::string(e.what()) + "; left out of the sphere steps");
        }
      }
  }
  DetectBalls(images, stems, threads, in);
  if (!stems.empty()) in->notes.push_back("spheres: no spheres.yaml; the ball was looked for in the images of " + std::to_string(stems.size()) +
                                          " frames without a board, and found in " + std::to_string(in->spheres.size()) + " images");
}

// An image in which the ball was found is a sphere frame's, not a board frame that failed: its
// "no complete board found" warning (detection looks for a board in every image first) is dropped,
// and one note counts them. On basketball every one of its 50 images warned.
void DropBoardWarningsOfBallImages(const std::vector<SphereObservation>& spheres, CalibrationInput* in) {
  std::set<std::string> ball_images;
  for (const auto& s : spheres) ball_images.insert(s.camera + "/" + s.stem + ".");
  std::vector<std::string> kept;
  int dropped = 0;
  for (const auto& p : in->problems) {
    bool ball = false;
    if (p.find("board found") != std::string::npos)
      for (const auto& img : ball_images) ball = ball || p.find("/" + img) != std::string::npos;
    if (ball) ++dropped;
    else kept.push_back(p);
  }
  in->problems.swap(kept);
  if (dropped > 0) in->notes.push_back("spheres: " + std::to_string(dropped) + " images that show the ball and no board are sphere frames, not failed board frames");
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
        Progress("detect: " + std::to_string(done) + "/" + std::to_string(total) + " images");
      }
    });
    in.problems.insert(in.problems.end(), det.problems.begin(), det.problems.end());
    KeepCornersOfUnreadableCameras(cache, ds, &det);
    // Kept for CommitCornerCache: the cache is written only when the command has succeeded, and a
    // detection that found no board is never cached (it would keep the dataset failing after the
    // images are fixed).
    if (options.write_corner_cache && !det.corners.empty()) {
      in.pending_cache_path = cache;
      in.pending_cache = det.corners;
    }
    Progress("corners: detected " + std::to_string(det.corners.size()) + " boards in " + std::to_string(det.images) + " images");
    in.notes = det.notes;
    KeepCompleteBoards(&in, det.corners, cache);
  }
  for (const auto& n : AgreeBoardNumbering(in.spec.board, in.image_sizes, &in.corners)) in.notes.push_back(n);
  // A sphere frame's depth map is the ball's (its stem in spheres.yaml, or the ball found in its
  // images), not a board's.
  if (ds.spec.sphere_radius_mm > 0 && !ds.has_spheres_file) DetectBallsInDataset(ds, options.threads, &in);
  else in.spheres = ds.spheres;
  std::set<std::string> sphere_stems;
  for (const auto& s : in.spheres) sphere_stems.insert(s.stem);
  DropBoardWarningsOfBallImages(in.spheres, &in);
  for (const char* sensor : {"depth", "wall"}) {
    const SensorFrames* s = ds.Sensor(sensor);
    if (!s) continue;
    std::vector<std::pair<std::string, std::string>> files(s->files.begin(), s->files.end());
    std::vector<cv::Mat1w> maps(files.size());
    std::vector<std::string> errors(files.size());
    ParallelFor(static_cast<int>(files.size()), [&](int i) {
      try {
        maps[i] = ReadDepthMap(files[i].second);
        errors[i] = DepthMapProblem(maps[i], ds.spec.depth);
        if (!errors[i].empty()) errors[i] = files[i].second + ": " + errors[i];
      } catch (const Error& e) {
        errors[i] = e.what();
      }
    }, options.threads);
    for (size_t i = 0; i < files.size(); ++i) {
      if (!errors[i].empty()) {
        in.problems.push_back(errors[i] + "; frame skipped");
        continue;
      }
      const bool ball = std::string(sensor) == "depth" && sphere_stems.count(files[i].first);
      (ball ? in.sphere_depth : std::string(sensor) == "depth" ? in.board_depth : in.wall_depth).emplace_back(files[i].first, maps[i]);
    }
  }
  // Depth was given, but none of it is depth: an error, not a calibration with an empty depth model.
  const size_t files = (ds.Sensor("depth") ? ds.Sensor("depth")->files.size() : 0) + (ds.Sensor("wall") ? ds.Sensor("wall")->files.size() : 0);
  if (files > 0 && in.board_depth.empty() && in.wall_depth.empty() && in.sphere_depth.empty())
    throw Error(ds.root, "none of the " + std::to_string(files) + " depth maps carries depth (for example " +
                             (in.problems.empty() ? std::string("?") : in.problems.back()) + ")");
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
    const std::set<std::string> balls(sim.sphere_stems.begin(), sim.sphere_stems.end());
    for (const auto& [name, cam] : sim.spec.cameras)
      if (sim.images.count(name))
        for (const auto& [stem, img] : sim.images.at(name))
          if (!balls.count(stem)) jobs.push_back({name, stem, &img});
    std::vector<Detection> det(jobs.size());
    ParallelFor(static_cast<int>(jobs.size()), [&](int i) { det[i] = DetectChessboard(*jobs[i].image, sim.spec.board, options.detect); },
                options.threads);
    std::vector<std::string> cameras;
    for (const auto& j : jobs) cameras.push_back(j.camera);
    in.notes = DetectionNotes(cameras, det);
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
  for (const auto& n : AgreeBoardNumbering(in.spec.board, in.image_sizes, &in.corners)) in.notes.push_back(n);
  const std::set<std::string> sphere_stems(sim.sphere_stems.begin(), sim.sphere_stems.end());
  if (sim.images.count("depth"))
    for (const auto& [stem, m] : sim.images.at("depth"))
      (sphere_stems.count(stem) ? in.sphere_depth : in.board_depth).emplace_back(stem, cv::Mat1w(m));
  in.spheres = sim.spheres;
  if (sim.scenario.level == SimulationLevel::kImage) DetectBalls(sim.images, sim.sphere_stems, options.threads, &in);
  if (sim.images.count("wall"))
    for (const auto& [stem, m] : sim.images.at("wall")) in.wall_depth.emplace_back(stem, cv::Mat1w(m));
  return in;
}

}  // namespace rigcal
