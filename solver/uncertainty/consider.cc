#include "solver/uncertainty/consider.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>

#include "residuals/cost_functions.h"
#include "solver/uncertainty/parameter_requests.h"

namespace rigcal {

namespace {

// A hold as a prior: this fraction of the spread. Tight enough that the covariance's H is the held
// estimate's (the prior's information exceeds the data's by 10^6 per spread), loose enough for the
// Jacobi-scaled factorisation (docs/joint.md, "Held is not known").
constexpr double kHoldFraction = 1e-3;

std::string Line(const std::string& what, double spread, const std::string& unit) {
  std::ostringstream s;
  s << std::setprecision(3) << what << ": held; its spread " << spread << unit << " is carried into the sigmas";
  return s.str();
}

}  // namespace

ConsiderHeld::ConsiderHeld(JointProblem* p, const JointOptions& o, bool shift_is_gauge) : p_(p), original_(p->holds()) {
  if (!o.consider_held) return;
  const JointBlocks& b = p->blocks();
  Holds relaxed = original_;
  auto user = [&](const std::string& name) { return o.hold.count(name) > 0; };
  // The shift (DecideHolds; a user's hold is theirs).
  std::vector<int> shift;
  if (b.has_depth && !shift_is_gauge && original_.shift_u && !user("shift") && !user("shift_u")) shift.push_back(0), relaxed.shift_u = false;
  if (b.has_depth && !shift_is_gauge && original_.shift_v && !user("shift") && !user("shift_v")) shift.push_back(1), relaxed.shift_v = false;
  // f(Z)'s shape parameters (DecideHolds).
  std::vector<int> shape;
  if (b.has_depth && !user("W"))
    for (int i : b.depth_model->ShapeParams(b.gauge.encoding))
      if (original_.depth_params.count(i)) shape.push_back(i), relaxed.depth_params.erase(i);
  // A pinhole camera's distortion held for lack of data (DecideDepthOnlyDistortion).
  std::vector<std::string> distortion;
  for (const auto& [cam, k] : b.intr)
    if (original_.blocks.count(cam + "_distortion") && !user(cam + "_distortion") && !original_.blocks.count(cam) &&
        cam == "ir" && b.has_depth && b.models.at(cam) == CameraModelType::kPinhole && k.size() == 9)
      distortion.push_back(cam), relaxed.blocks.erase(cam + "_distortion");
  const bool modes = b.has_depth && !original_.d_modes.empty(), flat = b.has_depth && original_.d_flat;
  if (shift.empty() && shape.empty() && distortion.empty() && !modes && !flat) return;
  p->SetHolds(relaxed);

  JointBlocks& mb = p->mutable_blocks();
  if (!shift.empty()) {
    AddHold(mb.shift, 2, shift, std::vector<double>(shift.size(), o.consider_shift_px));
    for (int i : shift) lines_.push_back(Line(i == 0 ? "shift_u" : "shift_v", o.consider_shift_px, " px"));
  }
  if (!shape.empty()) {
    AddHold(mb.depth_params.data(), static_cast<int>(mb.depth_params.size()), shape, std::vector<double>(shape.size(), o.consider_shape));
    const auto names = b.depth_model->SolveParamNames(b.gauge.encoding);
    for (int i : shape) lines_.push_back(Line("depth model " + names[i], o.consider_shape, " per metre"));
  }
  for (const std::string& cam : distortion) {
    std::vector<double>& k = mb.intr.at(cam);
    const Eigen::Matrix<double, 8, 5> at = PinholeDistortionAtCorners(k, b.dmap.width, b.dmap.height);
    std::vector<int> index;
    std::vector<double> sigma;
    for (int i = 0; i < 5; ++i) {
      const double most = at.col(i).cwiseAbs().maxCoeff();
      index.push_back(4 + i), sigma.push_back(most > 0 ? o.consider_distortion_px / most : 1.0);
    }
    AddHold(k.data(), static_cast<int>(k.size()), index, sigma);
    lines_.push_back(Line(cam + " distortion", o.consider_distortion_px, " px of displacement at the image corners per coefficient"));
  }
  const JointProblem::DHoldPriors d = p->DPriors();
  const bool disparity = p->measurement().encoding == DepthEncoding::kKinectDisparity;
  const std::string unit = disparity ? " disparity units" : " mm";
  if (modes && d.mode_sigma > 0) {
    const double spread = disparity ? o.consider_d_mode_disparity : o.consider_d_mode_mm;
    for (auto id : d.modes) modes_.push_back(id), scaled_[id] = std::pow(spread / d.mode_sigma, 2);
    lines_.push_back(Line("D's low-order modes", spread, unit + " at Z_ref"));
  }
  if (flat && d.flat_sigma > 0) {
    const double spread = (disparity ? o.consider_d_step_disparity : o.consider_d_step_mm) * o.d_cell_px / 16.0;
    for (auto id : d.flat) scaled_[id] = std::pow(spread / d.flat_sigma, 2);
    lines_.push_back(Line("D's shape (flat without walls)", spread, unit + " between neighbouring nodes"));
  }
}

void ConsiderHeld::AddHold(double* block, int size, const std::vector<int>& index, const std::vector<double>& spread) {
  std::vector<double> x0, sigma;
  for (size_t i = 0; i < index.size(); ++i) x0.push_back(block[index[i]]), sigma.push_back(kHoldFraction * spread[i]);
  const ceres::ResidualBlockId id = p_->problem().AddResidualBlock(new CoordinatePrior(size, index, x0, sigma), nullptr, block);
  added_.push_back(id);
  scaled_[id] = 1.0 / (kHoldFraction * kHoldFraction);
}

ConsiderHeld::~ConsiderHeld() {
  if (added_.empty() && scaled_.empty()) return;
  for (auto id : added_) p_->problem().RemoveResidualBlock(id);
  p_->SetHolds(original_);
}

std::vector<ceres::ResidualBlockId> ConsiderHeld::Priors() const {
  std::vector<ceres::ResidualBlockId> out = added_;
  out.insert(out.end(), modes_.begin(), modes_.end());
  return out;
}

std::function<double(ceres::ResidualBlockId)> ConsiderHeld::ScoreScale() const {
  if (scaled_.empty()) return {};
  auto scaled = std::make_shared<const std::unordered_map<ceres::ResidualBlockId, double>>(scaled_);
  return [scaled](ceres::ResidualBlockId id) {
    const auto it = scaled->find(id);
    return it != scaled->end() ? it->second : 1.0;
  };
}

}  // namespace rigcal
