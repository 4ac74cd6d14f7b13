#include "solver/uncertainty/camera_guard.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include <Eigen/Geometry>

#include "solver/joint/joint_noise.h"
#include "solver/uncertainty/parameter_requests.h"

namespace rigcal {
namespace {

// Every intrinsic of a camera with corners (the distortion too: kinect-v1-real seed 12's held-wrong D
// mean moved the colour camera's k1 by 5 of its joint sigmas while fx..cy stayed within 1.4 of
// theirs), and the transforms between such cameras.
bool IsGuarded(const std::string& name) {
  const size_t dot = name.find('.');
  if (dot == std::string::npos) return false;
  const std::string who = name.substr(0, dot);
  return who.rfind("depth", 0) != 0 && who != "D";
}

// The guarded value of `name` in `b`: an intrinsic, a translation, or the rotation vector (deg) of the
// left perturbation that takes the reference's rotation to b's.
double Value(const JointBlocks& b, const CameraReference& ref, const std::string& name) {
  const size_t dot = name.find('.');
  const std::string who = name.substr(0, dot), what = name.substr(dot + 1);
  if (who == "T_right_left" || who == "T_ir_left") {
    const PoseBlocks& now = who == "T_right_left" ? b.right_left : b.ir_left;
    const PoseBlocks& was = who == "T_right_left" ? ref.right_left : ref.ir_left;
    const int axis = what[1] - 'x';
    if (what[0] == 't') return now.t()[axis];
    const Eigen::Matrix3d dR = now.ToMatrix().topLeftCorner<3, 3>() * was.ToMatrix().topLeftCorner<3, 3>().transpose();
    const Eigen::AngleAxisd aa(dR);
    return (aa.angle() * aa.axis())(axis) * 180.0 / M_PI;
  }
  const auto names = IntrinsicNames(b.models.at(who));
  const size_t i = std::find(names.begin(), names.end(), what) - names.begin();
  return b.intr.at(who)[i];
}

}  // namespace

std::string GuardMove::Describe() const {
  std::ostringstream s;
  const bool rotation = name.size() > 3 && name[name.size() - 2] == 'r' && name.rfind("T_", 0) == 0;
  const bool translation = name.rfind("T_", 0) == 0 && !rotation;
  const std::string what = name.substr(name.find('.') + 1);
  const bool pixels = what == "fx" || what == "fy" || what == "cx" || what == "cy";
  const char* unit = rotation ? " deg" : translation ? " mm" : pixels ? " px" : "";
  s << std::setprecision(4) << name << " " << to << unit << " against " << from << " +- " << std::setprecision(3) << sigma << unit
    << " from the corners alone: " << std::setprecision(3) << sigmas() << " sigmas";
  return s.str();
}

// The corners' scatter beyond the robust estimate: per kind, the RMS of the normalised residuals within
// 5 (after EstimateNoise's 1.4826 MAD they are 1 for Gaussian noise). Detected corners have heavier
// tails than Gaussian ones (kinect-v2 at image level: left corners 0.025 px by the MAD, 0.041 px RMS as
// OpenCV's fit of the same corners has them), and sigmas from the MAD alone made the corners-only
// values look 1.6x surer than they are.
void ScaleToTheScatter(JointProblem* p) {
  const std::vector<double> r = p->Residuals();
  std::vector<double> sum(kNumResidualKinds, 0.0);
  std::vector<int> n(kNumResidualKinds, 0);
  size_t k = 0;
  for (const auto& info : p->infos()) {
    const int dim = IsDepthKind(info.kind) ? 1 : 2;
    for (int j = 0; j < dim; ++j)
      if (std::isfinite(r[k + j]) && std::abs(r[k + j]) < 5.0) sum[static_cast<int>(info.kind)] += r[k + j] * r[k + j], ++n[static_cast<int>(info.kind)];
    k += dim;
  }
  for (int kind = 0; kind < kNumResidualKinds; ++kind) {
    if (n[kind] < 20) continue;
    const double rms = std::sqrt(sum[kind] / n[kind]);
    if (rms > 1.0) p->SetNoiseScale(static_cast<ResidualKind>(kind), p->NoiseScale(static_cast<ResidualKind>(kind)) * rms);
  }
}

CameraReference CornerReference(JointProblem* corners, double corner_sigma_px, int threads) {
  CameraReference ref;
  EstimateNoise(corners, corner_sigma_px);
  ScaleToTheScatter(corners);
  std::vector<MarginalRequest> requests;
  for (const MarginalRequest& r : CalibrationRequests(*corners))
    if (IsGuarded(r.name)) requests.push_back(r);
  if (requests.empty()) return ref;
  JointProblem::RawResiduals raw(corners);
  const MarginalCovariance cov =
      ComputeMarginalCovariance(corners->problem(), corners->DataResidualIds(), requests, CovarianceOptions(*corners, threads));
  const JointBlocks& b = corners->blocks();
  ref.right_left = b.right_left;
  ref.ir_left = b.ir_left;
  for (size_t i = 0; i < requests.size(); ++i) {
    const double sigma = cov.Sigma(static_cast<int>(i));
    if (!(sigma > 0) || !std::isfinite(sigma)) continue;  // not determined by the corners: not guarded
    ref.names.push_back(requests[i].name);
    ref.sigmas.push_back(sigma);
    ref.values.push_back(0.0);
    ref.values.back() = Value(b, ref, requests[i].name);
  }
  return ref;
}

std::vector<GuardMove> GuardMoves(const JointBlocks& b, const CameraReference& ref) {
  std::vector<GuardMove> out;
  for (size_t i = 0; i < ref.names.size(); ++i) {
    GuardMove m;
    m.name = ref.names[i];
    m.from = ref.values[i];
    m.to = Value(b, ref, m.name);
    m.sigma = ref.sigmas[i];
    out.push_back(m);
  }
  std::sort(out.begin(), out.end(), [](const GuardMove& a, const GuardMove& c) { return a.sigmas() > c.sigmas(); });
  return out;
}

}  // namespace rigcal
