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

// How much f(Z) magnifies D over the data's depth beyond what the spreads allow for. D is defined in
// mm at Z_ref (f(Z_ref) = 1, residuals/depth_model_polynomial.h), and D's spreads (JointOptions::consider_*)
// were measured there with f of a physical shape: within its own spread, f = 1 + consider_shape (Z -
// Z_ref) reaches 1 + consider_shape max|Z - Z_ref| over the data. An f beyond that (held where the
// depth stage left it, passing near zero at Z_ref) makes a spread of D taken as D's own into far more
// correction: default-no-walls seed 11063386 has f from 340 at 0.8 m to -1960 at 3 m, and D's 0.75 mm
// per node gave the shift a sigma of 167 px for an error of 1.4. So D's spreads are divided and the
// shape's multiplied by |f|'s largest value over the data (2nd to 98th percentile) over that reach;
// at least 1, and 1 for the paper's W (1.8 over 0.8-3 m, within the reach of 2.0).
double ShapeMagnification(const JointProblem& p, double shape_spread_per_m) {
  const JointBlocks& b = p.blocks();
  if (!b.has_depth || b.gauge.encoding != DepthEncoding::kDepthMm || b.depth_model->ShapeParams(b.gauge.encoding).empty())
    return 1.0;
  auto f = [&](double m) {
    double z0 = 0, z1 = 0;
    if (!b.depth_model->Corrected(b.gauge, b.depth_params.data(), 0.0, m, &z0) ||
        !b.depth_model->Corrected(b.gauge, b.depth_params.data(), 1.0, m, &z1))
      return 0.0;
    return std::abs(z1 - z0);
  };
  std::vector<double> m;  // mm, as the encoding is
  for (const ResidualInfo& i : p.infos())
    if (IsDepthKind(i.kind) && i.z_mm > 0) m.push_back(i.z_mm);
  if (m.empty()) return 1.0;
  const double zr = b.gauge.z_ref_mm, at_ref = f(zr);
  if (!(at_ref > 0)) return 1.0;
  double most = 0, far = 0;  // f is a quadratic: its largest magnitude over the range is at an end or inside
  for (double q : {0.02, 0.25, 0.5, 0.75, 0.98}) {
    const auto at = m.begin() + static_cast<long>(q * static_cast<double>(m.size() - 1));
    std::nth_element(m.begin(), at, m.end());
    most = std::max(most, f(*at));
    far = std::max(far, std::abs(*at - zr));
  }
  const double reach = 1.0 + shape_spread_per_m * far / 1000.0;
  return std::max(1.0, most / at_ref / reach);
}

std::string Line(const std::string& what, double spread, const std::string& unit) {
  std::ostringstream s;
  s << std::setprecision(3) << what << ": held; its spread " << spread << unit << " is carried into the sigmas";
  return s.str();
}

}  // namespace

ConsiderHeld::ConsiderHeld(JointProblem* p, const JointOptions& o, bool shift_is_gauge, double d_structure)
    : p_(p), original_(p->holds()) {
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
  const double magnified = ShapeMagnification(*p, o.consider_shape);
  if (magnified > 1.0) {
    std::ostringstream s;
    s << std::setprecision(3) << "f(Z) magnifies D up to " << magnified << " times over the data's depth beyond a physical shape's reach: the "
      << "spreads of f's shape and of D below are of the correction f(Z) D (shape times, D divided by that)";
    lines_.push_back(s.str());
  }
  if (!shift.empty()) {
    AddHold(mb.shift, 2, shift, std::vector<double>(shift.size(), o.consider_shift_px));
    for (int i : shift) lines_.push_back(Line(i == 0 ? "shift_u" : "shift_v", o.consider_shift_px, " px"));
  }
  if (!shape.empty()) {
    const double spread = o.consider_shape * magnified;
    AddHold(mb.depth_params.data(), static_cast<int>(mb.depth_params.size()), shape, std::vector<double>(shape.size(), spread));
    const auto names = b.depth_model->SolveParamNames(b.gauge.encoding);
    for (int i : shape) lines_.push_back(Line("depth model " + names[i], spread, " per metre"));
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
  // D held flat and the board depth left with structure beyond its noise: the spreads measured on the
  // paper's D (JointOptions) are one sensor's; this one's D is larger by what the check measured.
  // Without it, a rig like the paper's with f(Z) D of 2.9 / 7.8 / 14.7 mm at 1 / 2 / 3 m (1.4 times
  // the paper's) and 15 boards had its IR cx 6.1 px off at a sigma of 1.16 (5.2 sigmas; the board
  // depth's pools scattering 2.8 times); with it 2.5 sigmas; with D twice the paper's 3.6, now 2.6
  // (docs/joint.md, "Held is not known").
  const double structure = flat ? std::max(1.0, d_structure) : 1.0;
  if (structure > 1.0) {
    std::ostringstream s;
    s << std::setprecision(3) << "with D held flat the board depth shows " << structure
      << " times the structure of the paper's D (its model-check pools' scatter, or its size at the solution): "
      << "D's spreads below are that many times the paper's";
    lines_.push_back(s.str());
  }
  if (modes && d.mode_sigma > 0) {
    const double spread = (disparity ? o.consider_d_mode_disparity : o.consider_d_mode_mm) * structure / magnified;
    for (auto id : d.modes) modes_.push_back(id), scaled_[id] = std::pow(spread / d.mode_sigma, 2);
    lines_.push_back(Line("D's low-order modes", spread, unit + " at Z_ref"));
  }
  if (flat && d.flat_sigma > 0) {
    const double spread = (disparity ? o.consider_d_step_disparity : o.consider_d_step_mm) * o.d_cell_px / 16.0 * structure / magnified;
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
