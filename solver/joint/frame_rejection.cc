#include "solver/joint/frame_rejection.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <Eigen/Core>

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>
#include <glog/logging.h>

#include "residuals/cost_functions.h"
#include "residuals/statistics.h"

namespace rigcal {
namespace {

constexpr double kCornerFloor = 3.0;      // median |r| / sigma; 1.18 for pure noise
constexpr double kCornerFactor = 3.0;
// |median r| / sigma of the depth noise, with kPoseSigmas the board depth's other bar. At 1.5,
// kinect-v1-handheld seed 22 (a fifth of the frames moved) kept one: after the first solve had fitted
// the moved frames in part and three had gone, it showed 1.33 of these and 12.2 pose sigmas, and
// T_left_ir ended 24 mm off; at 1.0, 1.5 mm (docs/joint.md, "Frames left out").
constexpr double kDepthMedianFloor = 1.0;
constexpr double kFrontShareFloor = 0.03; // share more than 5 sigma in front of the board
constexpr double kDepthShareFloor = 0.15; // share beyond 5 sigma either way
constexpr double kDepthFactor = 4.0;
// The depth median is judged against the corners-only pose, whose own error (0.3 px corners, a board
// at 1.5 m) puts good frames' medians up to 3.2x the median over frames (default rig, seed 1): 5x. At
// 6x, kinect-v1-real seed 12 kept both of its frames whose depth was from another moment (5.7x and
// 5.4x the median, 8.1 and 7.5 pose sigmas; the good frames at most 2.4x and 3.4), and their depth
// moved T_left_ir by 12 mm and the colour camera's k1 by 1.5 of its corners-only sigmas.
constexpr double kDepthMedianFactor = 5.0;
constexpr double kOutlierSigmas = 5.0;
constexpr double kPoseSigmas = 6.0;       // board depth median against the corners-only pose's depth sigma
constexpr int kMinCorners = 8, kMinDepth = 50;

// 0 for no values: a frame without figures is not an outlier.
double MedianOrZero(const std::vector<double>& v) { return v.empty() ? 0.0 : Median(v); }

struct Figures {
  std::vector<double> norm;  // corners: |r| / sigma per corner; depth: r / sigma per value (solution's pose)
  std::vector<double> physical;
  std::vector<double> norm_cp, physical_cp;  // board depth at the corners-only pose
  std::vector<double> z_mm;
};

// How far a frame's figure lies beyond its threshold (>1: out), for ranking.
struct Verdict {
  FrameRejection r;
  double severity = 0;
};

}  // namespace

std::string FrameRejection::Describe(const std::string& depth_unit) const {
  std::ostringstream s;
  s.precision(3);
  if (type.find("depth") != std::string::npos) {
    s << type << " of frame " << stem << ": mean residual " << mean_physical << " " << depth_unit << " at " << z_m
      << " m (at the corners' board pose), median " << median << " sigma of the depth noise";
    if (pose_sigmas != 0) s << " and " << pose_sigmas << " sigma of the pose";
    s << ", " << 100 * outlier_share << "% beyond 5 sigma over " << count
      << " values: the depth map disagrees with the cameras' board pose; left out";
  } else {
    s << type << " of frame " << stem << ": median residual " << median << " sigma (RMS " << mean_physical << " px) over "
      << count / 2 << " corners: this camera's view disagrees with the rest of the frame; left out";
  }
  return s.str();
}

std::map<std::string, CornerOnlyPose> CornerOnlyPoses(const JointProblem& problem,
                                                      const std::set<std::pair<std::string, std::string>>& excluded,
                                                      double corner_sigma_px) {
  const JointBlocks& b = problem.blocks();
  const CalibrationInput& in = problem.input();
  using PoseManifold = ceres::ProductManifold<ceres::QuaternionManifold, ceres::EuclideanManifold<3>>;
  static const double kOne = 1.0;
  std::map<std::string, CornerOnlyPose> poses;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& c : in.spec.board.Corners()) centre += c;
  centre /= in.spec.board.NumCorners();
  // Copies of the cameras and rig transforms: held, and the problem's own blocks left untouched.
  std::map<std::string, std::vector<double>> intr;
  for (const auto& [cam, v] : b.intr) intr[cam] = v;
  PoseBlocks right_left = b.right_left, ir_left = b.ir_left;
  for (const std::string& stem : b.stems) {
    PoseBlocks pose = b.left_board.at(stem);
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem local(po);
    PoseManifold manifold;
    int corners = 0;
    for (const auto& ob : in.corners) {
      if (ob.stem != stem || !intr.count(ob.camera)) continue;
      const std::string type = ob.camera + " corners";
      if (excluded.count({type, stem})) continue;
      double* ip = intr.at(ob.camera).data();
      PoseBlocks* rig = ob.camera == "right" ? &right_left : &ir_left;
      for (size_t i = 0; i < ob.points.size(); ++i) {
        const Eigen::Vector3d X = in.spec.board.Corner(ob.ids[i]);
        ceres::CostFunction* cf = DispatchModel(b.models.at(ob.camera), [&](auto m) -> ceres::CostFunction* {
          using Model = decltype(m);
          if (ob.camera == "left") return LeftCornerResidual<Model>::Create(X, ob.points[i], 1.0, &kOne);
          return RigCornerResidual<Model>::Create(X, ob.points[i], 1.0, &kOne);
        });
        if (ob.camera == "left") local.AddResidualBlock(cf, new ceres::CauchyLoss(1.0), ip, pose.data());
        else local.AddResidualBlock(cf, new ceres::CauchyLoss(1.0), ip, rig->data(), pose.data());
        local.SetParameterBlockConstant(ip);
        if (ob.camera != "left") local.SetParameterBlockConstant(rig->data());
        ++corners;
      }
    }
    if (corners < kMinCorners) continue;
    local.SetManifold(pose.data(), &manifold);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 20;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &local, &summary);
    if (!summary.IsSolutionUsable()) continue;
    CornerOnlyPose& out = poses[stem];
    out.pose = pose;
    // The centre's depth in ir against the pose's tangent (finite differences through the manifold),
    // propagated through the pose's covariance (unit corner sigma, scaled by corner_sigma_px^2).
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks = {{pose.data(), pose.data()}};
    double C[36];
    if (!cov.Compute(blocks, &local) || !cov.GetCovarianceBlockInTangentSpace(pose.data(), pose.data(), C)) continue;
    const Eigen::Matrix4d T_ir_left = ir_left.ToMatrix();
    auto depth = [&](const PoseBlocks& x) { return ApplyTransform(T_ir_left * x.ToMatrix(), centre).z(); };
    Eigen::Matrix<double, 1, 6> J;
    for (int k = 0; k < 6; ++k) {
      double delta[6] = {0, 0, 0, 0, 0, 0};
      delta[k] = 1e-6;
      PoseBlocks moved;
      manifold.Plus(pose.data(), delta, moved.data());
      J(k) = (depth(moved) - depth(pose)) / 1e-6;
    }
    const Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> Cm(C);
    out.centre_depth_sigma_mm = corner_sigma_px * std::sqrt(std::max(0.0, (J * Cm * J.transpose())(0, 0)));
  }
  return poses;
}

std::vector<FrameRejection> JudgeFrames(JointProblem* problem, const std::set<std::pair<std::string, std::string>>& excluded,
                                        const FrameRejectionOptions& options) {
  const JointBlocks& b = problem->blocks();
  const auto& infos = problem->infos();
  const ResidualValues values = EvaluateResiduals(problem);
  // Board depth at the corners-only poses; every pose block restored afterwards.
  ResidualValues at_corner_poses;
  std::map<std::string, CornerOnlyPose> corner_poses;
  if (problem->Count(ResidualKind::kBoardDepth) > 0) {
    double corner_sigma = NAN;
    for (const ResidualInfo& info : infos)
      if (info.kind == ResidualKind::kLeft) {
        corner_sigma = info.sigma * problem->NoiseScale(ResidualKind::kLeft);
        break;
      }
    corner_poses = CornerOnlyPoses(*problem, excluded, std::isfinite(corner_sigma) ? corner_sigma : 0.1);
    JointBlocks& mb = problem->mutable_blocks();
    // Values copied into the same blocks: the problem holds their addresses.
    const BoardPoses saved = mb.left_board;
    for (const auto& [stem, c] : corner_poses) mb.left_board.at(stem) = c.pose;
    at_corner_poses = EvaluateResiduals(problem);
    for (const auto& [stem, pose] : saved) mb.left_board.at(stem) = pose;
  }
  // In front of the board is a nearer surface: its measurement is below the prediction when the
  // measurement grows with Z (depth in mm, and Kinect's raw disparity with c1 < 0), above it
  // otherwise; the model's own dm/dZ at 2 m says which.
  double dm_dz = 1.0;
  {
    const JointBlocks& b = problem->blocks();
    double m;
    if (b.has_depth && b.depth_model && !b.depth_model->Measured(b.gauge, b.depth_params.data(), 0.0, 2000.0, &m, &dm_dz, nullptr, nullptr))
      dm_dz = 1.0;
  }
  const double front_sign = dm_dz > 0 ? -1.0 : 1.0;
  // (type, stem) -> figures
  std::map<std::pair<std::string, std::string>, Figures> frames;
  for (size_t i = 0; i < infos.size(); ++i) {
    const ResidualInfo& info = infos[i];
    const bool depth = IsDepthKind(info.kind);

    const std::string& stem = info.kind == ResidualKind::kWallDepth ? b.wall_stems.at(info.frame) : b.stems.at(info.frame);
    Figures& f = frames[{ResidualKindName(info.kind), stem}];
    const int k = values.first[i];
    // A row without a value (NaN, JointProblem::Residuals) is no evidence either way.
    if (depth) {
      if (info.kind == ResidualKind::kBoardDepth && !at_corner_poses.first.empty() && std::isfinite(at_corner_poses.normalised[k])) {
        f.norm_cp.push_back(at_corner_poses.normalised[k]);
        f.physical_cp.push_back(at_corner_poses.physical[k]);
      }
      if (!std::isfinite(values.normalised[k])) continue;
      f.norm.push_back(values.normalised[k]);
      f.physical.push_back(values.physical[k]);
      f.z_mm.push_back(info.z_mm);
    } else {
      if (!std::isfinite(values.normalised[k]) || !std::isfinite(values.normalised[k + 1])) continue;
      f.norm.push_back(std::hypot(values.normalised[k], values.normalised[k + 1]));
      f.physical.push_back(std::hypot(values.physical[k], values.physical[k + 1]));
    }
  }
  // Per type: each frame's figures and the medians over frames.
  std::map<std::string, std::vector<std::pair<std::string, FrameRejection>>> by_type;
  for (const auto& [key, f] : frames) {
    const bool depth = key.first.find("depth") != std::string::npos;
    if (static_cast<int>(f.norm.size()) < (depth ? kMinDepth : kMinCorners)) continue;
    FrameRejection r;
    r.type = key.first, r.stem = key.second;
    if (depth) {
      r.count = static_cast<int>(f.norm.size());
      // The median at the corners-only pose (board depth), else at the solution's (walls).
      r.median = MedianOrZero(f.norm_cp.empty() ? f.norm : f.norm_cp);
      const auto cp = corner_poses.find(key.second);
      if (!f.physical_cp.empty() && cp != corner_poses.end() && cp->second.centre_depth_sigma_mm > 0) {
        // The pose's depth sigma in the measurement's unit at the frame's depth (Kinect disparity: a
        // unit is about 11 mm at 2 m; divided by the sigma in mm, moved boards of kinect-v1-real came
        // out at 0.85 "pose sigmas" and stayed in).
        double m = 0, dmdz = 1.0;
        const JointBlocks& jb = problem->blocks();
        if (!(jb.has_depth && jb.depth_model &&
              jb.depth_model->Measured(jb.gauge, jb.depth_params.data(), 0.0, MedianOrZero(f.z_mm), &m, &dmdz, nullptr, nullptr)))
          dmdz = 1.0;
        r.pose_sigmas = MedianOrZero(f.physical_cp) / (cp->second.centre_depth_sigma_mm * std::abs(dmdz));
      }
      int beyond = 0, front = 0;
      double sum = 0;
      for (size_t i = 0; i < f.norm.size(); ++i)
        beyond += std::abs(f.norm[i]) > kOutlierSigmas, front += f.norm[i] * front_sign > kOutlierSigmas, sum += f.physical[i];
      r.outlier_share = static_cast<double>(beyond) / f.norm.size();
      r.front_share = static_cast<double>(front) / f.norm.size();
      r.mean_physical = sum / f.norm.size();
      if (!f.physical_cp.empty()) {
        double sum_cp = 0;
        for (double x : f.physical_cp) sum_cp += x;
        r.mean_physical = sum_cp / f.physical_cp.size();
      }
      r.z_m = MedianOrZero(f.z_mm) / 1000.0;
    } else {
      r.count = 2 * static_cast<int>(f.norm.size());
      r.median = MedianOrZero(f.norm);
      double sq = 0;
      for (double p : f.physical) sq += p * p;
      r.mean_physical = std::sqrt(sq / f.physical.size());
    }
    by_type[key.first].emplace_back(key.second, r);
  }
  std::vector<Verdict> out;
  for (const auto& [type, list] : by_type) {
    const bool depth = type.find("depth") != std::string::npos;
    std::vector<double> medians, shares, fronts;
    for (const auto& [stem, r] : list)
      medians.push_back(std::abs(r.median)), shares.push_back(r.outlier_share), fronts.push_back(r.front_share);
    const double m_limit = depth ? std::max(kDepthMedianFloor, kDepthMedianFactor * MedianOrZero(medians))
                                 : std::max(kCornerFloor, kCornerFactor * MedianOrZero(medians));
    const double s_limit = std::max(kDepthShareFloor, kDepthFactor * MedianOrZero(shares));
    const double f_limit = std::max(kFrontShareFloor, kDepthFactor * MedianOrZero(fronts));
    int already = 0;
    for (const auto& e : excluded) already += e.first == type;
    const int cap = static_cast<int>(std::floor(options.max_share * (list.size() + already)));
    std::vector<Verdict> flagged;
    for (const auto& [stem, r] : list) {
      if (options.keep.count(stem)) continue;
      // Board depth: the median must exceed both its noise limit and 6 sigmas of the corners-only pose.
      const double median_severity =
          depth && r.type == "board depth" ? std::min(std::abs(r.median) / m_limit, std::abs(r.pose_sigmas) / kPoseSigmas)
                                           : std::abs(r.median) / m_limit;
      const double severity = depth ? std::max({median_severity, r.outlier_share / s_limit, r.front_share / f_limit}) : median_severity;
      VLOG(1) << "frame judge: " << type << " " << stem << " median " << r.median << " (limit " << m_limit << ") share "
              << r.outlier_share << " (limit " << s_limit << ") pose sigmas " << r.pose_sigmas << " in front " << r.front_share << " (limit " << f_limit
              << ") severity " << severity;
      if (severity > 1.0) flagged.push_back({r, severity});
    }
    std::sort(flagged.begin(), flagged.end(), [](const Verdict& a, const Verdict& c) { return a.severity > c.severity; });
    for (const Verdict& v : flagged) {
      if (already >= cap) break;  // a bad calibration must not throw away most of the data
      out.push_back(v);
      ++already;
    }
  }
  // At most one residual type per frame per round: depth first, then the worst corners.
  std::sort(out.begin(), out.end(), [](const Verdict& a, const Verdict& c) {
    const bool da = a.r.type.find("depth") != std::string::npos, dc = c.r.type.find("depth") != std::string::npos;
    return da != dc ? da : a.severity > c.severity;
  });
  std::vector<FrameRejection> result;
  std::set<std::string> frames_taken;
  for (const Verdict& v : out)
    if (frames_taken.insert(v.r.type.find("wall") != std::string::npos ? "w" + v.r.stem : v.r.stem).second) result.push_back(v.r);
  return result;
}

}  // namespace rigcal
