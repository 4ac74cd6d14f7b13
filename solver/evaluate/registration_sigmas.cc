#include "solver/evaluate/registration_sigmas.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "residuals/depth_model.h"
#include "residuals/rigid.h"

namespace rigcal {

namespace {

// The parameters that move the sensor's registration, as the covariance names them
// (docs/conventions.md "Uncertainty"), and which uncertainty block and name hold each one's sigma.
struct RegistrationParameter {
  std::string covariance_name, block, name;
};
std::vector<RegistrationParameter> RegistrationParameters(const RigCalibration& calib) {
  std::vector<RegistrationParameter> out;
  for (const char* n : {"tx", "ty", "tz", "rx", "ry", "rz"}) out.push_back({std::string("T_ir_left.") + n, "T_left_ir", n});
  for (const char* n : {"shift_u", "shift_v"}) out.push_back({std::string("depth.") + n, "depth", n});
  if (const DepthModel* m = calib.depth ? FindDepthModel(calib.depth->model) : nullptr)
    for (const std::string& n : m->SolveParamNames(calib.depth->measurement.encoding)) out.push_back({"depth_model." + n, "depth_model", n});
  const auto u = calib.uncertainty.find("ir");
  static const char* const kPinhole[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  const size_t n = calib.Has("ir") ? calib.cameras.at("ir").params.size() : 0;
  for (size_t i = 0; i < n; ++i) {
    const std::string name = u != calib.uncertainty.end() && i < u->second.names.size() ? u->second.names[i] : (i < 9 ? kPinhole[i] : "");
    if (!name.empty()) out.push_back({"ir." + name, "ir", name});
  }
  return out;
}

// The depth model moved by `delta` in its solve parametrisation (SolveParamNames' order) with D_solve
// kept (docs/joint.md, "Gauge"), all at once in the gauge of the calibration's own parameters (the
// solve made its gauge from its start's; for herrera that moves the reference disparity of 2 m by
// the start's error, a few units).
void MoveDepthModel(RigCalibration* c, const std::vector<double>& delta) {
  DepthCalibration& dc = *c->depth;
  const DepthModel& m = *FindDepthModel(dc.model);
  const DepthGauge g = m.MakeGauge(dc.params, dc.measurement.encoding);
  std::vector<double> solve(delta.size());
  double k = 1;
  m.ToSolve(g, dc.params, solve.data(), &k);
  for (size_t i = 0; i < solve.size(); ++i) solve[i] += delta[i];
  dc.params = m.FromSolve(g, solve.data(), k);
}

// The calibration with parameter k (RegistrationParameters' order) moved by `d`; the IR camera's
// parameters follow the transform's, the shift's and the depth model's. The depth model's moves are
// gathered in `model_delta` (by `model_index`) and made at once by MoveDepthModel.
void Move(RigCalibration* c, const RegistrationParameter& p, size_t k, double d, size_t first_ir, int model_index,
          std::vector<double>* model_delta) {
  if (k < 6) {
    Eigen::Matrix4d T = InverseTransform(*c->T_left_ir);
    if (k < 3) {
      T(static_cast<int>(k), 3) += d;
    } else {
      const Eigen::Vector3d axis = Eigen::Vector3d::Unit(static_cast<int>(k - 3));
      T.block<3, 3>(0, 0) = Eigen::AngleAxisd(d * M_PI / 180.0, axis).toRotationMatrix() * T.block<3, 3>(0, 0);
    }
    c->T_left_ir = InverseTransform(T);
  } else if (p.block == "depth") {
    (p.name == "shift_u" ? c->depth->shift_u_px : c->depth->shift_v_px) += d;
  } else if (p.block == "depth_model") {
    (*model_delta)[static_cast<size_t>(model_index)] += d;
  } else {
    c->cameras.at("ir").params[k - first_ir] += d;
  }
}

}  // namespace

std::vector<RigCalibration> RegistrationSigmaDirections(const RigCalibration& calib, std::string* note) {
  if (!calib.T_left_ir || !calib.depth || !calib.Has("ir")) return {};
  const std::vector<RegistrationParameter> params = RegistrationParameters(calib);
  const DepthModel* model = FindDepthModel(calib.depth->model);
  const std::vector<std::string> model_names = model ? model->SolveParamNames(calib.depth->measurement.encoding) : std::vector<std::string>();
  const size_t first_ir = static_cast<size_t>(std::find_if(params.begin(), params.end(), [](const RegistrationParameter& p) { return p.block == "ir"; }) - params.begin());
  // Each parameter's row in the covariance, or its sigma from the uncertainty blocks (then alone).
  std::vector<size_t> used;
  std::vector<int> row;
  std::vector<double> sigma;
  std::vector<std::string> missing;
  for (size_t k = 0; k < params.size(); ++k) {
    int r = -1;
    if (calib.covariance) {
      const auto& names = calib.covariance->names;
      const auto it = std::find(names.begin(), names.end(), params[k].covariance_name);
      if (it != names.end()) r = static_cast<int>(it - names.begin());
    }
    double sd = NAN;
    if (r >= 0) {
      sd = std::sqrt(calib.covariance->matrix(r, r));
    } else if (const auto u = calib.uncertainty.find(params[k].block); u != calib.uncertainty.end()) {
      const auto it = std::find(u->second.names.begin(), u->second.names.end(), params[k].name);
      if (it != u->second.names.end() && static_cast<size_t>(it - u->second.names.begin()) < u->second.stddev.size())
        sd = u->second.stddev[static_cast<size_t>(it - u->second.names.begin())];
    }
    if (sd == 0) continue;  // held on request: known
    if (!std::isfinite(sd)) {
      missing.push_back(params[k].covariance_name);
      continue;
    }
    used.push_back(k), row.push_back(r), sigma.push_back(sd);
  }
  if (note) {
    *note = used.empty() ? "the calibration has no sigmas of what moves the sensor's registration" : "";
    if (!missing.empty() && !used.empty()) {
      *note = "without sigmas (undetermined or not given), not carried:";
      for (const std::string& m : missing) *note += " " + m;
    }
  }
  if (used.empty()) return {};
  const int n = static_cast<int>(used.size());
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      cov(i, j) = row[i] >= 0 && row[j] >= 0 ? calib.covariance->matrix(row[i], row[j]) : (i == j ? sigma[i] * sigma[i] : 0.0);
  if (!cov.allFinite()) return {};
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  std::vector<RigCalibration> out;
  for (int e = 0; e < n; ++e) {
    const double lambda = eig.eigenvalues()(e);
    if (!(lambda > 0)) continue;
    const Eigen::VectorXd d = eig.eigenvectors().col(e) * std::sqrt(lambda);
    RigCalibration c = calib;
    // Rotations of T_ir_left: the left perturbation composed one axis at a time (the sigma
    // directions' rotations are small: their order matters at second order only).
    std::vector<double> model_delta(model_names.size(), 0.0);
    for (int i = 0; i < n; ++i) {
      const auto it = std::find(model_names.begin(), model_names.end(), params[used[i]].name);
      const int model_index = params[used[i]].block == "depth_model" ? static_cast<int>(it - model_names.begin()) : -1;
      Move(&c, params[used[i]], used[i], d(i), first_ir, model_index, &model_delta);
    }
    if (std::any_of(model_delta.begin(), model_delta.end(), [](double x) { return x != 0.0; })) MoveDepthModel(&c, model_delta);
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace rigcal
