#include "solver/uncertainty/parameter_requests.h"

#include <cmath>
#include <memory>
#include <set>
#include <unordered_map>

#include <Eigen/Dense>

#include "solver/uncertainty/projection_uncertainty.h"

namespace rigcal {

// The tangent index of an ambient coordinate of a block, -1 when it is held.
int TangentIndex(JointProblem& p, const double* block, int ambient) {
  if (!p.problem().HasParameterBlock(const_cast<double*>(block)) || p.problem().IsParameterBlockConstant(const_cast<double*>(block)))
    return -1;
  const JointBlocks& b = p.blocks();
  const Holds& h = p.holds();
  std::set<int> held;
  if (block == b.shift) {
    if (h.shift_u || h.blocks.count("shift_u")) held.insert(0);
    if (h.shift_v || h.blocks.count("shift_v")) held.insert(1);
  } else if (block == b.depth_params.data()) {
    held = h.depth_params;
    for (int i : b.depth_model->AlwaysHeld(b.gauge.encoding)) held.insert(i);
  } else {
    for (const auto& [cam, v] : b.intr)  // "<camera>_distortion" (JointProblem::SetHolds)
      if (block == v.data() && h.blocks.count(cam + "_distortion"))
        for (int i = 4; i < static_cast<int>(v.size()); ++i) held.insert(i);
  }
  if (held.count(ambient)) return -1;
  int index = 0;
  for (int i = 0; i < ambient; ++i) index += held.count(i) ? 0 : 1;
  return index;
}

// Requests for every parameter the calibration reports, in natural units: intrinsics as they are,
// transforms as translation (mm) and left-perturbation rotation vector (deg; the quaternion
// manifold's tangent is half the rotation vector), shift (px), the depth model's solve parameters,
// and the D nodes the registered-depth sigma needs.
std::vector<MarginalRequest> CalibrationRequests(JointProblem& p) {
  const JointBlocks& b = p.blocks();
  std::vector<MarginalRequest> out;
  auto add = [&](const std::string& name, const double* block, int ambient, double coef = 1.0) {
    const int t = TangentIndex(p, block, ambient);
    if (t >= 0) out.push_back({name, {{{block, t}, coef}}});
  };
  for (const auto& [cam, v] : b.intr) {
    const auto names = IntrinsicNames(b.models.at(cam));
    for (size_t i = 0; i < names.size(); ++i) add(cam + "." + names[i], v.data(), static_cast<int>(i));
  }
  // A pose block's tangent is [half the rotation vector of the left perturbation, translation].
  const double deg = 2.0 * 180.0 / M_PI;
  for (const auto& [solved, pose] : {std::make_pair(std::string("T_right_left"), &b.right_left), std::make_pair(std::string("T_ir_left"), &b.ir_left)}) {
    const auto names = TransformParameterNames(solved);
    double* block = const_cast<double*>(pose->data());
    if (!p.problem().HasParameterBlock(block) || p.problem().IsParameterBlockConstant(block)) continue;
    for (int i = 0; i < 3; ++i) out.push_back({names[i], {{{block, 3 + i}, 1.0}}});
    for (int i = 0; i < 3; ++i) out.push_back({names[3 + i], {{{block, i}, deg}}});
  }
  if (b.has_depth) {
    add("depth.shift_u", b.shift, 0);
    add("depth.shift_v", b.shift, 1);
    const auto names = b.depth_model->SolveParamNames(b.gauge.encoding);
    for (size_t i = 0; i < names.size(); ++i) add("depth_model." + names[i], b.depth_params.data(), static_cast<int>(i));
    for (int node : RegisteredDepthNodes(b)) add("D." + std::to_string(node), &b.dmap.nodes[node], 0);
  }
  return out;
}

MarginalOptions CovarianceOptions(const JointProblem& p, int threads, const ModelCheck* check) {
  const JointBlocks& b = p.blocks();
  MarginalOptions mo;
  mo.threads = threads;
  mo.block_name = [&b](const double* block) -> std::string {
    for (const auto& [cam, v] : b.intr)
      if (block == v.data()) return cam;
    if (block == b.right_left.data()) return "T_left_right";
    if (block == b.ir_left.data()) return "T_left_ir";
    if (block == b.shift) return "depth shift";
    if (block == b.depth_params.data()) return "depth model";
    if (!b.dmap.nodes.empty() && block >= b.dmap.nodes.data() && block < b.dmap.nodes.data() + b.dmap.nodes.size()) return "D";
    for (const auto& [stem, m] : b.wall_m)
      if (block == m.data()) return "wall planes";
    return "board poses";
  };
  if (check) {
    double scale[kNumResidualKinds];
    bool any = false;
    for (int k = 0; k < kNumResidualKinds; ++k) {
      const double d = check->Dispersion(static_cast<ResidualKind>(k));
      scale[k] = 1.0 / (d * d);
      any = any || d != 1.0;
    }
    if (any) {
      auto kinds = std::make_shared<std::unordered_map<ceres::ResidualBlockId, int>>();
      for (const ResidualInfo& info : p.infos()) (*kinds)[info.id] = static_cast<int>(info.kind);
      std::vector<double> s(scale, scale + kNumResidualKinds);
      mo.information_scale = [kinds, s](ceres::ResidualBlockId id) {
        auto it = kinds->find(id);
        return it == kinds->end() ? 1.0 : s[it->second];  // regularisers keep their weight
      };
    }
  }
  return mo;
}

Eigen::Matrix<double, 8, 5> PinholeDistortionAtCorners(const std::vector<double>& k, int width, int height) {
  Eigen::Matrix<double, 8, 5> out;
  const double fx = k[0], fy = k[1], cx = k[2], cy = k[3];
  int row = 0;
  for (double fu : {0.05, 0.95})
    for (double fv : {0.05, 0.95}) {
      const double x = (fu * width - cx) / fx, y = (fv * height - cy) / fy, r2 = x * x + y * y;
      out.row(row++) << fx * x * r2, fx * x * r2 * r2, fx * 2 * x * y, fx * (r2 + 2 * x * x), fx * x * r2 * r2 * r2;
      out.row(row++) << fy * y * r2, fy * y * r2 * r2, fy * (r2 + 2 * y * y), fy * 2 * x * y, fy * y * r2 * r2 * r2;
    }
  return out;
}

// The low-order modes of D (mean, x, y, x y) as functionals of the data nodes.
std::vector<MarginalRequest> DModeRequests(JointProblem& p) {
  const JointBlocks& b = p.blocks();
  const std::vector<int>& nodes = p.DataNodes();
  std::vector<MarginalRequest> out;
  if (nodes.size() < 8) return out;
  Eigen::MatrixXd B(nodes.size(), 4);
  for (size_t i = 0; i < nodes.size(); ++i) {
    const Eigen::Vector2d q = b.dmap.NodePosition(nodes[i]);
    B.row(i) << 1.0, q.x(), q.y(), q.x() * q.y();
  }
  const Eigen::MatrixXd P = (B.transpose() * B).ldlt().solve(B.transpose());
  const char* names[4] = {"D mean", "D slope in u", "D slope in v", "D saddle"};
  for (int m = 0; m < 4; ++m) {
    MarginalRequest r{names[m], {}};
    for (size_t i = 0; i < nodes.size(); ++i) {
      const int t = TangentIndex(p, &b.dmap.nodes[nodes[i]], 0);
      if (t >= 0) r.terms.push_back({{&b.dmap.nodes[nodes[i]], t}, P(m, i)});
    }
    out.push_back(r);
  }
  return out;
}

}  // namespace rigcal
