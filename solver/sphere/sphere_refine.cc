#include "solver/sphere/sphere_refine.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "io/error.h"
#include "residuals/rigid.h"
#include "residuals/sphere.h"
#include "residuals/sphere_depth_residual.h"

namespace rigcal {

namespace {

// The solve's unknowns. T_ir_left = [exp(dr) R0 | t]: dr is the left perturbation of the file's
// convention (docs/conventions.md, "Uncertainty"), so its covariance is the one to write.
struct Unknowns {
  std::map<std::string, std::vector<double>> intr;  // per camera with outlines, and "ir"
  Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();
  double dr[3] = {0, 0, 0};
  double t[3] = {0, 0, 0};
  std::vector<Eigen::Vector3d> centres;  // per frame, left frame, mm
  // Raw disparity: the depth model's solve parameters (residuals/depth_model.h), estimated with the
  // rest; depth in mm is taken as exact, as DCCT takes it (model null).
  const DepthModel* model = nullptr;
  DepthGauge gauge;
  std::vector<double> solve;
};

// One outline point of camera `model` seeing the ball; residual = OutlineAngle / angle_per_px / sigma,
// with angle_per_px the angle one pixel across the outline subtends there (at the start's intrinsics:
// the residual is in pixels for a pinhole off-axis and for a fisheye alike; as angle x fx, the outline
// noise came out 0.46 px for 0.5).
template <typename Model>
struct OutlineCost {
  Eigen::Vector2d px;
  double radius, angle_per_px, sigma;
  bool through_ir;  // the camera is the ir camera: the centre goes through T_ir_left

  template <typename T>
  bool operator()(const T* intr, const T* dr, const T* t, const T* centre, T* res) const {
    T ray[3];
    const T pix[2] = {T(px.x()), T(px.y())};
    if (!Model::Unproject(intr, pix, ray)) return false;
    T c[3] = {centre[0], centre[1], centre[2]};
    if (through_ir) {
      // c_ir = exp(dr) R0 c + t: R0 is folded into the centre by the caller (R0c), dr rotates it.
      T rc[3];
      ceres::AngleAxisRotatePoint(dr, c, rc);
      for (int i = 0; i < 3; ++i) c[i] = rc[i] + t[i];
    }
    res[0] = OutlineAngle(ray, c, T(radius)) / T(angle_per_px * sigma);
    return true;
  }
};

// One depth point (u, v, Z) of the ball: its measured Z against the Z where its ray (an undistorted
// pinhole, shift zero as in DCCT) meets the ball's near surface, over sigma; a ray that misses the
// ball (at its rim) counts its distance from the surface instead. Measured on dcct-spheres (50
// realizations): with the distance |Z ray - c| - r for every point, noise along the ray made a bias
// of 11 standard errors in the depth fx and 8 in T_left_ir's z (0.46 mm).
struct DepthPointCost {
  Eigen::Vector3d p;
  double radius, sigma;
  Eigen::Matrix3d R0;

  template <typename T>
  bool operator()(const T* dk, const T* dr, const T* t, const T* centre, T* res) const {
    const T px[2] = {T(p.x()), T(p.y())};
    T d[3];
    if (!PinholeModel::Unproject(dk, px, d)) return false;
    T c0[3], c[3];
    for (int i = 0; i < 3; ++i) c0[i] = T(R0(i, 0)) * centre[0] + T(R0(i, 1)) * centre[1] + T(R0(i, 2)) * centre[2];
    ceres::AngleAxisRotatePoint(dr, c0, c);
    for (int i = 0; i < 3; ++i) c[i] += t[i];
    T z;
    if (BallDepthAlongRay(d, c, T(radius), &z)) {
      res[0] = (T(p.z()) - z) / T(sigma);
      return true;
    }
    T d2 = T(0);
    for (int i = 0; i < 3; ++i) {
      const T e = T(p.z()) * d[i] - c[i];
      d2 += e * e;
    }
    res[0] = (sqrt(d2) - T(radius)) / T(sigma);
    return true;
  }
};

// An outline cost with R0 applied inside (the template above rotates by dr only).
template <typename Model>
struct OutlineCostR0 {
  OutlineCost<Model> inner;
  Eigen::Matrix3d R0;
  template <typename T>
  bool operator()(const T* intr, const T* dr, const T* t, const T* centre, T* res) const {
    if (!inner.through_ir) return inner(intr, dr, t, centre, res);
    T c0[3];
    for (int i = 0; i < 3; ++i) c0[i] = T(R0(i, 0)) * centre[0] + T(R0(i, 1)) * centre[1] + T(R0(i, 2)) * centre[2];
    return inner(intr, dr, t, c0, res);
  }
};

Unknowns StartFrom(const CalibrationInput& in, const DcctResult& start) {
  Unknowns x;
  for (const auto& [name, cam] : start.calib.cameras) x.intr[name] = cam.params;
  const Eigen::Matrix4d T_ir_left = InverseTransform(*start.calib.T_left_ir);
  x.R0 = T_ir_left.topLeftCorner<3, 3>();
  for (int i = 0; i < 3; ++i) x.t[i] = T_ir_left(i, 3);
  if (in.spec.depth.encoding != DepthEncoding::kDepthMm) {
    const DepthCalibration& dc = *start.calib.depth;
    x.model = &dc.Model();
    x.gauge = x.model->MakeGauge(dc.params, dc.measurement.encoding);
    x.solve.resize(x.model->NumSolveParams(dc.measurement.encoding));
    double k = 1.0;
    x.model->ToSolve(x.gauge, dc.params, x.solve.data(), &k);
  }
  // Each ball's centre refitted through the refined depth camera, into the left frame.
  const Camera& d = start.calib.cameras.at("ir");
  for (const auto& f : start.frames) {
    std::vector<Eigen::Vector3d> pts;
    for (const auto& p : f.ball_pixels) pts.emplace_back(p.z() * (p.x() - d.cx()) / d.fx(), p.z() * (p.y() - d.cy()) / d.fy(), p.z());
    SphereFit fit;
    const Eigen::Vector3d c_ir = FitSphere(pts, in.spec.sphere_radius_mm, &fit) ? fit.centre : f.centre_depth;
    x.centres.push_back(ApplyTransform(*start.calib.T_left_ir, c_ir));
  }
  return x;
}

struct Built {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<ceres::ResidualBlockId> outline, depth;
};

// The angle between the rays of `px` and of the pixel one step along `dir` (radians); 0 where the
// model has no ray.
double AnglePerPixel(const Camera& cam, const Eigen::Vector2d& px, const Eigen::Vector2d& dir) {
  Eigen::Vector3d a, b;
  if (!cam.Unproject(px - 0.5 * dir, &a) || !cam.Unproject(px + 0.5 * dir, &b)) return 0.0;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}


Built BuildProblem(const CalibrationInput& in, const DcctResult& start, const SphereRefineOptions& o, double sigma_px,
                   double sigma_depth, Unknowns* x) {
  Built b;
  b.problem = std::make_unique<ceres::Problem>();
  ceres::Problem& P = *b.problem;
  const double r = in.spec.sphere_radius_mm;
  for (size_t k = 0; k < start.frames.size(); ++k) {
    const DcctFrame& f = start.frames[k];
    for (const auto& obs : in.spheres) {
      if (obs.stem != f.stem || !x->intr.count(obs.camera)) continue;
      const Camera& cam = start.calib.cameras.at(obs.camera);
      const bool ir = obs.camera == "ir";
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (const auto& px : obs.points) mean += px / obs.points.size();
      for (const auto& px : obs.points) {
        const double per_px = AnglePerPixel(cam, px, (px - mean).normalized());
        if (!(per_px > 0)) continue;
        ceres::CostFunction* cf = DispatchModel(cam.model, [&](auto model) -> ceres::CostFunction* {
          using M = decltype(model);
          using C = OutlineCostR0<M>;
          return new ceres::AutoDiffCostFunction<C, 1, M::kNumParams, 3, 3, 3>(new C{{px, r, per_px, sigma_px, ir}, x->R0});
        });
        b.outline.push_back(P.AddResidualBlock(cf, new ceres::HuberLoss(3.0), x->intr.at(obs.camera).data(), x->dr, x->t,
                                               x->centres[k].data()));
      }
    }
    const size_t step = std::max<size_t>(1, f.ball_pixels.size() / std::max(1, o.depth_points));
    const double* dk = x->intr.at("ir").data();  // the current depth camera: the rays' incidence at the current centres
    const auto map = std::find_if(in.sphere_depth.begin(), in.sphere_depth.end(), [&](const auto& m) { return m.first == f.stem; });
    const cv::Mat* raw = map == in.sphere_depth.end() ? nullptr : &map->second;
    if (x->model && !raw) throw Error(in.source, "sphere frame " + f.stem + ": its depth map is missing");
    const Eigen::Vector3d c_ir = x->R0 * x->centres[k] + Eigen::Vector3d(x->t[0], x->t[1], x->t[2]);
    for (size_t i = 0; i < f.ball_pixels.size(); i += step) {
      // Grazing rays near the rim are left out: there the depth changes without bound with the
      // centre's lateral position, and the linearised covariance claimed information they do not
      // carry (dcct-spheres: colour cy and T_left_ir's rx scattered 3.5 and 3.1 times their sigmas).
      // Judged from the pixel's ray alone (the angle beta it makes with the centre's direction gives
      // the incidence, sin(theta) = |c| sin(beta) / r), never from its measured depth: a choice that
      // depended on the noise biased the depth fx by 34 standard errors. The ray through the current
      // depth camera, not the start's: through a start 1.7% off in f (the disparity start's), the
      // rays kept depended on the start, and from DCCT's start and from the truth the colour fx came
      // out 527.0 and 524.4 px (basketball without lens distortion or D, observation level, seed 1);
      // through the current camera 524.3 from both.
      const Eigen::Vector3d& q = f.ball_pixels[i];
      const double qpx[2] = {q.x(), q.y()};
      Eigen::Vector3d ray;
      if (!PinholeModel::Unproject(dk, qpx, ray.data())) continue;
      if (!RayAwayFromRim(ray, c_ir, r)) continue;
      if (x->model) {
        // Raw disparity: the residual in the sensor's measurement, through the depth model.
        const BallPixel bp{q.x(), q.y(), in.spec.depth.Value(raw->at<uint16_t>(static_cast<int>(q.y()), static_cast<int>(q.x())))};
        auto* cf = new BallMeasurementCost(bp, r, sigma_depth, x->R0, *x->model, x->gauge);
        b.depth.push_back(P.AddResidualBlock(cf, new ceres::HuberLoss(3.0), x->intr.at("ir").data(), x->dr, x->t, x->centres[k].data(),
                                             x->solve.data()));
        continue;
      }
      auto* cf = new ceres::AutoDiffCostFunction<DepthPointCost, 1, PinholeModel::kNumParams, 3, 3, 3>(new DepthPointCost{f.ball_pixels[i], r, sigma_depth, x->R0});
      b.depth.push_back(P.AddResidualBlock(cf, new ceres::HuberLoss(3.0), x->intr.at("ir").data(), x->dr, x->t, x->centres[k].data()));
    }
  }
  // The depth model: what shapes D's effect (D is zero here) and what the model always holds stay.
  if (x->model && P.HasParameterBlock(x->solve.data())) {
    const std::vector<int> held = HeldWithoutPattern(*x->model, x->gauge.encoding);
    if (held.size() == x->solve.size()) P.SetParameterBlockConstant(x->solve.data());
    else if (!held.empty()) P.SetManifold(x->solve.data(), new ceres::SubsetManifold(static_cast<int>(x->solve.size()), held));
  }
  // What is held: each lens's tangential p1, p2 (a pinhole's), and a lens's whole distortion unless
  // its option frees it (SphereRefineOptions).
  for (auto& [name, v] : x->intr) {
    const int n = static_cast<int>(v.size());
    std::vector<int> held;
    // Freed, a lens's radial coefficients only (a pinhole's k1 k2 k3; the other models' all): with
    // all five of the colour lens freed on dcct-spheres (no distortion), roll and pitch scattered 2.2x
    // and 4.3x wider; on basketball (seed 1) k1 k2 k3 left the colour f 1.2 px off, k1 k2 alone 1.95.
    const bool pinhole = start.calib.cameras.at(name).model == CameraModelType::kPinhole;
    const bool free_lens = name == "ir" ? o.depth_distortion : o.colour_distortion;
    for (int i = 4; i < n; ++i)
      if (!free_lens || (pinhole && (i == 6 || i == 7))) held.push_back(i);
    if (!held.empty() && P.HasParameterBlock(v.data())) P.SetManifold(v.data(), new ceres::SubsetManifold(n, held));
  }
  return b;
}

double RobustScale(ceres::Problem& P, const std::vector<ceres::ResidualBlockId>& ids, double sigma) {
  std::vector<double> a;
  for (auto id : ids) {
    double r = 0;
    if (P.EvaluateResidualBlock(id, false, nullptr, &r, nullptr)) a.push_back(std::abs(r) * sigma);
  }
  if (a.empty()) return sigma;
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  return std::max(1e-6, 1.4826 * a[a.size() / 2]);
}

ceres::Solver::Summary Solve(ceres::Problem* P, const SphereRefineOptions& o) {
  ceres::Solver::Options so;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = std::max(1, o.threads);
  so.linear_solver_type = ceres::SPARSE_SCHUR;
  ceres::Solver::Summary s;
  ceres::Solve(so, P, &s);
  return s;
}

// Ceres' covariance of the intrinsics (fx fy cx cy and the freed distortion) and T_ir_left; false
// when Ceres cannot compute it (a rank-deficient problem: the calibration then has no sigmas).
bool WriteUncertainty(ceres::Problem& P, Unknowns& x, RigCalibration* calib) {
  ceres::Covariance::Options co;
  // Sparse QR (SuiteSparse): the problem is of full rank (the left camera is the frame); a dense SVD
  // would hold the whole Jacobian (about 140 000 rows here).
  co.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks;
  std::vector<const double*> list;
  for (auto& [name, v] : x.intr) list.push_back(v.data());
  list.push_back(x.dr);
  list.push_back(x.t);
  if (x.model) list.push_back(x.solve.data());
  for (const double* a : list) blocks.emplace_back(a, a);
  if (!cov.Compute(blocks, &P)) return false;
  for (auto& [name, v] : x.intr) {
    const int n = static_cast<int>(v.size());
    std::vector<double> C(n * n);
    cov.GetCovarianceBlock(v.data(), v.data(), C.data());
    Uncertainty u;
    u.names = IntrinsicNames(calib->cameras.at(name).model);
    for (int i = 0; i < n; ++i) u.stddev.push_back(std::sqrt(std::max(0.0, C[i * n + i])));
    u.note = "1 sigma, px and unitless; 0: held constant (sphere refinement, docs/spheres.md)";
    calib->uncertainty[name] = u;
  }
  double Cr[9], Ct[9];
  cov.GetCovarianceBlock(x.dr, x.dr, Cr);
  cov.GetCovarianceBlock(x.t, x.t, Ct);
  Uncertainty u;
  u.names = {"tx", "ty", "tz", "rx", "ry", "rz"};
  for (int i = 0; i < 3; ++i) u.stddev.push_back(std::sqrt(std::max(0.0, Ct[4 * i])));
  for (int i = 0; i < 3; ++i) u.stddev.push_back(std::sqrt(std::max(0.0, Cr[4 * i])) * 180.0 / M_PI);
  u.note = "1 sigma of T_ir_left: translation mm, rotation vector deg (sphere refinement)";
  calib->uncertainty["T_left_ir"] = u;
  if (x.model) {
    // The conversion's solve parameters, in the board joint's block; those held (what shapes D's
    // effect: D is zero here) 0, as held intrinsics are.
    const int n = static_cast<int>(x.solve.size());
    std::vector<double> C(n * n);
    cov.GetCovarianceBlock(x.solve.data(), x.solve.data(), C.data());
    Uncertainty m;
    m.names = x.model->SolveParamNames(x.gauge.encoding);
    for (int i = 0; i < n; ++i) m.stddev.push_back(std::sqrt(std::max(0.0, C[i * n + i])));
    for (int i : HeldWithoutPattern(*x.model, x.gauge.encoding)) m.stddev[i] = 0.0;
    m.note = std::string("1 sigma of the ") + x.model->Name() +
             " model's solve parameters (docs/joint.md, \"Gauge\"); 0: held constant, what shapes D's effect, D being zero (sphere refinement)";
    calib->uncertainty["depth_model"] = m;
  }
  return true;
}

}  // namespace

SphereRefineResult RefineOnSpheres(const CalibrationInput& in, const DcctResult& start, const SphereRefineOptions& o) {
  SphereRefineResult out;
  std::ostringstream log;
  Unknowns x = StartFrom(in, start);
  double sigma_px = 0.5, sigma_depth = 1.0;
  ceres::Solver::Summary s;
  Built b;
  for (int pass = 0; pass < 2; ++pass) {
    b = BuildProblem(in, start, o, sigma_px, sigma_depth, &x);
    s = Solve(b.problem.get(), o);
    if (s.termination_type == ceres::FAILURE) throw Error(in.source, "the sphere refinement failed: " + s.message);
    out.iterations += static_cast<int>(s.iterations.size());
    sigma_px = RobustScale(*b.problem, b.outline, sigma_px);
    sigma_depth = RobustScale(*b.problem, b.depth, sigma_depth);
    log << "sphere refinement pass " << pass + 1 << ": " << s.iterations.size() << " iterations ("
        << ceres::TerminationTypeToString(s.termination_type) << "), " << b.outline.size() << " outline and " << b.depth.size()
        << " depth residuals; noise outline " << sigma_px << " px, depth " << sigma_depth << " " << in.spec.depth.Unit() << "\n";
  }
  out.outline_sigma_px = sigma_px;
  out.depth_sigma = sigma_depth;
  out.calib = start.calib;
  for (auto& [name, v] : x.intr) out.calib.cameras[name].params = v;
  Eigen::Matrix4d T_ir_left = Eigen::Matrix4d::Identity();
  T_ir_left.topLeftCorner<3, 3>() = RotationFromAxisAngle(Eigen::Vector3d(x.dr[0], x.dr[1], x.dr[2])) * x.R0;
  T_ir_left.topRightCorner<3, 1>() = Eigen::Vector3d(x.t[0], x.t[1], x.t[2]);
  out.calib.T_left_ir = InverseTransform(T_ir_left);
  if (x.model) out.calib.depth->params = x.model->FromSolve(x.gauge, x.solve.data(), 1.0);
  out.calib.provenance["method"] = "sphere refinement from dcct";
  out.radius = CheckBallRadius(in, out.calib, start.frames);
  log << out.radius.note << "\n";
  if (o.covariance) {
    // With the noise the residuals show: the last solve's weights were the pass before's estimate.
    b = BuildProblem(in, start, o, sigma_px, sigma_depth, &x);
    if (!WriteUncertainty(*b.problem, x, &out.calib))
      log << "sphere refinement: the covariance could not be computed (the problem is rank deficient): no sigmas written\n";
  }
  out.log = log.str();
  return out;
}

SphereRefineResult CalibrateOnSpheres(const CalibrationInput& in, const SphereRefineOptions& o) {
  DcctOptions d;
  d.threads = o.threads;
  const DcctResult start = RunDcct(in, d);
  SphereRefineResult r = RefineOnSpheres(in, start, o);
  r.log = start.log + r.log;
  return r;
}

}  // namespace rigcal
