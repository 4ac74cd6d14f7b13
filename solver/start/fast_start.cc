#include "solver/start/fast_start.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <map>
#include <sstream>

#include <ceres/ceres.h>
#include <glog/logging.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>
#include <opencv2/calib3d.hpp>

#include "io/error.h"
#include "io/rectification.h"
#include "residuals/cost_functions.h"
#include "residuals/rigid.h"
#include "residuals/statistics.h"
#include "solver/staged/depth_only_start.h"
#include "solver/staged/rig_geometry.h"

namespace rigcal {
namespace {

constexpr int kMinViews = 4;

struct MonoFit {
  Camera cam;
  std::map<std::string, PoseBlocks> poses;  // T_cam_board per kept view
  std::vector<std::string> views;
  double rms = NAN;
};

// RMS of each view through `cam` at the board pose from its own corners (PnP); 1e9 without a pose.
std::vector<double> PnpViewRms(const CalibrationInput& in, const std::string& name, const Camera& cam,
                               const std::vector<std::string>& views, std::map<std::string, PoseBlocks>* poses) {
  const BoardSpec& board = in.spec.board;
  std::vector<double> rms;
  for (const auto& s : views) {
    const auto& pts = in.Find(name, s)->points;
    Eigen::Matrix4d T;
    if (!BoardPoseFromCorners(cam, board, pts, &T)) {
      rms.push_back(1e9);
      continue;
    }
    double sq = 0;
    for (int i = 0; i < board.NumCorners(); ++i) {
      Eigen::Vector2d px;
      sq += cam.Project(ApplyTransform(T, board.Corner(i)), &px) ? (px - pts[i]).squaredNorm() : 1e6;
    }
    rms.push_back(std::sqrt(sq / board.NumCorners()));
    if (poses) (*poses)[s] = PoseBlocks::FromMatrix(T);
  }
  return rms;
}

// The closed-form guess: the principal point at the image centre, no distortion, and the focal
// length whose PnP fits are best (median view RMS) among a few around the model's usual start.
// Pinhole: cv::initCameraMatrix2D from the views' homographies; fisheye: max(width, height) / pi, the
// start of cv::fisheye::calibrate, which is 0.6-1.6x off for lenses of 100-200 degrees; the scan
// over 0.5-2x covers both.
Camera InitialCamera(const CalibrationInput& in, const std::string& name, CameraModelType model,
                     const std::vector<std::string>& views) {
  const cv::Size size = in.image_sizes.at(name);
  double f0 = std::max(size.width, size.height) / M_PI;
  if (model == CameraModelType::kPinhole) {
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    for (const auto& s : views) {
      obj.emplace_back(), img.emplace_back();
      const auto& pts = in.Find(name, s)->points;
      for (int i = 0; i < in.spec.board.NumCorners(); ++i) {
        const Eigen::Vector3d X = in.spec.board.Corner(i);
        obj.back().emplace_back(static_cast<float>(X.x()), static_cast<float>(X.y()), 0.f);
        img.back().emplace_back(static_cast<float>(pts[i].x()), static_cast<float>(pts[i].y()));
      }
    }
    try {
      const cv::Mat K = cv::initCameraMatrix2D(obj, img, size, 1.0);
      const double f = K.at<double>(0, 0);
      if (std::isfinite(f) && f > 0) f0 = f;
    } catch (const cv::Exception&) {
      // Degenerate homographies (all views parallel): the scan below still finds a start.
    }
  }
  // The scan on at most 8 views spread over the set: a focal length 25% off shows in any of them.
  std::vector<std::string> probe;
  const size_t stride = std::max<size_t>(1, views.size() / 8);
  for (size_t v = 0; v < views.size() && probe.size() < 8; v += stride) probe.push_back(views[v]);
  const int n = NumDistortion(model);
  Camera best;
  double best_rms = 1e18;
  for (double k : {0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0}) {
    const Camera c = Camera::Make(model, size.width, size.height, f0 * k, f0 * k, 0.5 * (size.width - 1),
                                  0.5 * (size.height - 1), std::vector<double>(n, 0.0));
    const double rms = Median(PnpViewRms(in, name, c, probe, nullptr));
    if (rms < best_rms) best_rms = rms, best = c;
  }
  return best;
}

// The camera and its views' poses by Ceres (Cauchy loss at 1 px): intrinsics and one pose per view.
void RefineMono(const CalibrationInput& in, const std::string& name, int threads, MonoFit* fit) {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  using PoseManifold = ceres::ProductManifold<ceres::QuaternionManifold, ceres::EuclideanManifold<3>>;
  PoseManifold manifold;
  static const double kOne = 1.0;
  double* intr = fit->cam.params.data();
  for (const auto& s : fit->views) {
    PoseBlocks& pose = fit->poses.at(s);
    const auto& pts = in.Find(name, s)->points;
    for (int i = 0; i < in.spec.board.NumCorners(); ++i) {
      ceres::CostFunction* cf = DispatchModel(fit->cam.model, [&](auto m) -> ceres::CostFunction* {
        return LeftCornerResidual<decltype(m)>::Create(in.spec.board.Corner(i), pts[i], 1.0, &kOne);
      });
      problem.AddResidualBlock(cf, new ceres::CauchyLoss(1.0), intr, pose.data());
    }
    problem.SetManifold(pose.data(), &manifold);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = 50;
  // Converged as far as OpenCV's own calibration goes (tests/solver/start/fast_start_test.cc pins the result
  // to cv::fisheye::calibrate and cv::calibrateCamera): 11-12 iterations on 34 views.
  so.function_tolerance = 1e-10;
  so.num_threads = std::max(threads, 1);
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE) throw Error(name + ": the fast start's refinement failed: " + summary.message);
}

// Per-view RMS at the fit's poses.
std::vector<double> FitViewRms(const CalibrationInput& in, const std::string& name, const MonoFit& fit) {
  std::vector<double> rms;
  const BoardSpec& board = in.spec.board;
  for (const auto& s : fit.views) {
    const Eigen::Matrix4d T = fit.poses.at(s).ToMatrix();
    const auto& pts = in.Find(name, s)->points;
    double sq = 0;
    for (int i = 0; i < board.NumCorners(); ++i) {
      Eigen::Vector2d px;
      sq += fit.cam.Project(ApplyTransform(T, board.Corner(i)), &px) ? (px - pts[i]).squaredNorm() : 1e6;
    }
    rms.push_back(std::sqrt(sq / board.NumCorners()));
  }
  return rms;
}

// Finite, positive focal lengths within 10x of each other, the principal point inside the image.
bool Plausible(const Camera& c) {
  for (double p : c.params)
    if (!std::isfinite(p)) return false;
  return c.fx() > 0 && c.fy() > 0 && c.fx() < 10 * c.fy() && c.fy() < 10 * c.fx() && c.cx() > 0 && c.cx() < c.width &&
         c.cy() > 0 && c.cy() < c.height;
}

MonoFit FitCamera(const CalibrationInput& in, const std::string& name, int threads, double max_rms_px,
                  std::vector<std::string>* log) {
  MonoFit fit;
  const CameraModelType model = in.spec.cameras.at(name).model;
  fit.views = in.StemsWith({name});
  if (static_cast<int>(fit.views.size()) < kMinViews)
    throw Error(name + ": " + std::to_string(fit.views.size()) + " views with complete boards, at least " +
                std::to_string(kMinViews) + " are needed");
  fit.cam = InitialCamera(in, name, model, fit.views);
  // Views without a PnP pose through the guess (a board seen edge-on) are left out of the start.
  std::vector<std::string> kept;
  const std::vector<double> guess = PnpViewRms(in, name, fit.cam, fit.views, &fit.poses);
  for (size_t v = 0; v < fit.views.size(); ++v)
    if (guess[v] < 1e9) kept.push_back(fit.views[v]);
  fit.views = kept;
  // Refine, then drop the worst view while it is an outlier (4x the median and above 1 px, as the
  // staged procedure does), refining again after each drop.
  for (int round = 0; round < 20; ++round) {
    if (static_cast<int>(fit.views.size()) < kMinViews)
      throw Error(name + ": only " + std::to_string(fit.views.size()) + " views have a board pose, at least " +
                  std::to_string(kMinViews) + " are needed");
    RefineMono(in, name, threads, &fit);
    const std::vector<double> rms = FitViewRms(in, name, fit);
    const double median = Median(rms);
    const size_t worst = std::max_element(rms.begin(), rms.end()) - rms.begin();
    if (rms[worst] <= std::max(4.0 * median, 1.0)) {
      double sq = 0;
      for (double r : rms) sq += r * r;
      fit.rms = std::sqrt(sq / rms.size());
      break;
    }
    std::ostringstream s;
    s << name << " (fast start): view " << fit.views[worst] << " has RMS " << rms[worst] << " px against a median of "
      << median << " px; left out of the start";
    log->push_back(s.str());
    fit.poses.erase(fit.views[worst]);
    fit.views.erase(fit.views.begin() + worst);
  }
  if (!(fit.rms <= max_rms_px)) {
    std::ostringstream s;
    s << name << ": the fast start reaches an RMS of " << fit.rms << " px (at most " << max_rms_px << " px expected)";
    throw Error(s.str());
  }
  if (!Plausible(fit.cam)) throw Error(name + ": the fast start's intrinsics are not plausible (focal length or principal point)");
  return fit;
}

}  // namespace

StagedResult FastStart(const CalibrationInput& in, int threads, double max_rms_px) {
  if (!in.HasCamera("left")) throw Error("the rig has no left camera");
  StagedResult res;
  // The cameras are independent until their transforms: one thread each (single-threaded Ceres).
  std::map<std::string, MonoFit> fits;
  std::map<std::string, std::future<MonoFit>> jobs;
  std::map<std::string, std::vector<std::string>> logs;
  for (const auto& [name, spec] : in.spec.cameras) logs[name];
  const auto launch = threads == 1 ? std::launch::deferred : std::launch::async;
  const bool depth_only = IsDepthOnly(in);
  for (const auto& [name, spec] : in.spec.cameras) {
    if (depth_only && name == "ir") continue;  // started from the depth maps below
    std::vector<std::string>* log = &logs.at(name);
    const std::string cam = name;
    jobs[name] = std::async(launch, [&in, cam, max_rms_px, log] {
      const auto t0 = std::chrono::steady_clock::now();
      MonoFit f = FitCamera(in, cam, 1, max_rms_px, log);
      LOG(INFO) << "fast start: " << cam << " " << CameraModelName(f.cam.model) << ", f " << f.cam.fx() << " px, RMS " << f.rms
                << " px over " << f.views.size() << " views ("
                << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s)";
      return f;
    });
  }
  std::string failure;
  for (auto& [name, job] : jobs) {
    try {
      fits[name] = job.get();
    } catch (const std::exception& e) {
      if (failure.empty()) failure = e.what();
    }
    res.log.insert(res.log.end(), logs.at(name).begin(), logs.at(name).end());
  }
  if (!failure.empty()) throw Error(failure);
  for (const auto& [name, f] : fits) {
    res.calib.cameras[name] = f.cam;
    res.mono_rms_px[name] = f.rms;
    res.views[name] = f.views;
  }
  const MonoFit& left = fits.at("left");
  for (const auto& [stem, pose] : left.poses) res.T_left_board[stem] = pose.ToMatrix();
  for (const char* name : {"right", "ir"}) {
    if (!fits.count(name)) continue;
    std::vector<std::string> both;
    const MonoFit& f = fits.at(name);
    std::set_intersection(left.views.begin(), left.views.end(), f.views.begin(), f.views.end(), std::back_inserter(both));
    double rms = NAN;
    std::vector<std::string>& used = res.views[std::string("left-") + name];
    const Eigen::Matrix4d T = RigFromBoardPoses(in, left.cam, name, f.cam, both, &rms, &used);
    if (static_cast<int>(used.size()) < kMinViews)
      throw Error(std::string("left-") + name + ": " + std::to_string(used.size()) + " views with board poses in both cameras, at least " +
                  std::to_string(kMinViews) + " are needed");
    (std::string(name) == "right" ? res.calib.T_left_right : res.calib.T_left_ir) = T;
  }
  if (res.calib.Has("right")) res.rect = ComputeRectification(res.calib);
  if (depth_only) DepthOnlyStart(in, res.T_left_board, &res.calib, &res.log, &res.depth_disagreeing, &res.depth_worst_first);
  if (in.spec.has_depth && res.calib.Has("ir")) {
    DepthCalibration depth;
    depth.measurement = in.spec.depth;
    depth.model = DefaultDepthModelName(depth.measurement.encoding);  // the caller may choose another
    depth.params = depth.Model().Identity(depth.measurement.encoding);
    res.calib.depth = depth;
    StagedDepth sd;
    sd.provisional = true;
    res.depth = sd;
  }
  res.calib.provenance["method"] = "fast start (rigcal: closed-form guess, Ceres per camera)";
  res.calib.provenance["source"] = in.source;
  return res;
}

}  // namespace rigcal
