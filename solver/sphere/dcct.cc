#include "solver/sphere/dcct.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>

#include "io/error.h"
#include "residuals/rigid.h"
#include "residuals/sphere.h"
#include "solver/sphere/disparity_start.h"
#include "solver/sphere/sphere_features.h"

namespace rigcal {

namespace {

constexpr int kMinFrames = 6;  // the DLT's 11 unknowns from 2 equations per ball, with a margin

// The depth camera DCCT starts from: the dataset's camera matrix when it gives one, else
// f = 0.9 x width at the image centre (as a depth-only sensor starts, docs/conventions.md).
Camera StartDepthCamera(const CalibrationInput& in, const std::string& name) {
  const CameraSpec& spec = in.spec.cameras.at(name);
  const cv::Size size = in.image_sizes.at(name);
  if (spec.camera_matrix.size() == 9)
    return Camera::Make(CameraModelType::kPinhole, size.width, size.height, spec.camera_matrix[0], spec.camera_matrix[4],
                        spec.camera_matrix[2], spec.camera_matrix[5], {0, 0, 0, 0, 0});
  const double f = 0.9 * size.width;
  return Camera::Make(CameraModelType::kPinhole, size.width, size.height, f, f, 0.5 * (size.width - 1), 0.5 * (size.height - 1),
                      {0, 0, 0, 0, 0});
}

// Step 1: per sphere frame, the outline ellipse and the ball in the depth map; a frame without
// either is named and left out.
std::vector<DcctFrame> ExtractFrames(const CalibrationInput& in, const DcctOptions& o, const Camera& depth_cam,
                                     const DepthCorrector* to_mm, std::vector<std::string>* problems) {
  std::vector<DcctFrame> frames;
  const double r = in.spec.sphere_radius_mm;
  for (const auto& frame : in.sphere_depth) {
    const std::string& stem = frame.first;
    const cv::Mat1w& raw = frame.second;
    const auto obs = std::find_if(in.spheres.begin(), in.spheres.end(),
                                  [&](const SphereObservation& s) { return s.camera == o.colour && s.stem == stem; });
    if (obs == in.spheres.end()) {
      problems->push_back(o.colour + "/" + stem + ": no outline of the ball; frame left out");
      continue;
    }
    OutlineEllipse e;
    if (const std::string why = FitOutlineEllipse(obs->points, &e); !why.empty()) {
      problems->push_back(o.colour + "/" + stem + ": " + why + "; frame left out");
      continue;
    }
    const BallInDepth ball = FindBallInDepth(raw, in.spec.depth, depth_cam, r, std::hash<std::string>{}(stem), to_mm);
    if (!ball.problem.empty()) {
      problems->push_back("depth/" + stem + ": " + ball.problem + "; frame left out");
      continue;
    }
    DcctFrame f{stem, e.centre, e.conic, e.rms_px, e.radius_px, {}, ball.pixels, ball.fit.centre};
    const size_t step = std::max<size_t>(1, ball.pixels.size() / std::max(1, o.depth_points));
    for (size_t i = 0; i < ball.pixels.size(); i += step) f.depth_pixels.push_back(ball.pixels[i]);
    frames.push_back(std::move(f));
  }
  return frames;
}

// The DLT of x ~ P X (Hartley's normalisation), decomposed as P = K [R | t] with K upper triangular
// and positive on its diagonal (skew dropped: DCCT's colour camera has none).
bool DecomposedDlt(const std::vector<Eigen::Vector3d>& X, const std::vector<Eigen::Vector2d>& x, Eigen::Matrix3d* K,
                   Eigen::Matrix4d* T) {
  const int n = static_cast<int>(X.size());
  Eigen::Vector3d mX = Eigen::Vector3d::Zero();
  Eigen::Vector2d mx = Eigen::Vector2d::Zero();
  for (int i = 0; i < n; ++i) mX += X[i], mx += x[i];
  mX /= n, mx /= n;
  double sX = 0, sx = 0;
  for (int i = 0; i < n; ++i) sX += (X[i] - mX).norm(), sx += (x[i] - mx).norm();
  sX = std::sqrt(3.0) * n / sX, sx = std::sqrt(2.0) * n / sx;
  Eigen::MatrixXd A(2 * n, 12);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector4d Xh((X[i] - mX).x() * sX, (X[i] - mX).y() * sX, (X[i] - mX).z() * sX, 1);
    const Eigen::Vector2d xn = (x[i] - mx) * sx;
    A.row(2 * i) << Xh.transpose(), Eigen::RowVector4d::Zero(), -xn.x() * Xh.transpose();
    A.row(2 * i + 1) << Eigen::RowVector4d::Zero(), Xh.transpose(), -xn.y() * Xh.transpose();
  }
  const Eigen::VectorXd p = Eigen::JacobiSVD<Eigen::MatrixXd>(A, Eigen::ComputeFullV).matrixV().col(11);
  Eigen::Matrix<double, 3, 4> Pn;
  Pn << p.segment<4>(0).transpose(), p.segment<4>(4).transpose(), p.segment<4>(8).transpose();
  Eigen::Matrix3d Tx = Eigen::Matrix3d::Identity();
  Tx(0, 0) = Tx(1, 1) = sx, Tx(0, 2) = -sx * mx.x(), Tx(1, 2) = -sx * mx.y();
  Eigen::Matrix4d TX = Eigen::Matrix4d::Identity();
  TX.topLeftCorner<3, 3>() *= sX;
  TX.topRightCorner<3, 1>() = -sX * mX;
  Eigen::Matrix<double, 3, 4> P = Tx.inverse() * Pn * TX;
  // The sign that puts the centres in front of the camera.
  if ((P.row(2) * Eigen::Vector4d(mX.x(), mX.y(), mX.z(), 1))(0) < 0) P = -P;
  cv::Mat M(3, 3, CV_64F), Kc, Rc;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M.at<double>(i, j) = P(i, j);
  cv::RQDecomp3x3(M, Kc, Rc);
  Eigen::Matrix3d Ke, Re;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Ke(i, j) = Kc.at<double>(i, j), Re(i, j) = Rc.at<double>(i, j);
  for (int i = 0; i < 3; ++i)
    if (Ke(i, i) < 0) Ke.col(i) *= -1, Re.row(i) *= -1;
  if (Re.determinant() < 0) return false;
  const double scale = Ke(2, 2);
  const Eigen::Vector3d t = Ke.inverse() * P.col(3);
  *K = Ke / scale;
  (*K)(0, 1) = 0;
  *T = MakeTransform(Re, t);
  return K->allFinite() && T->allFinite() && (*K)(0, 0) > 0 && (*K)(1, 1) > 0;
}

// The projected centre of each ball from its ellipse's centre; with no estimate of the centre's depth
// yet (T empty), the ellipse centre itself (off by r^2 / Z^2 of its distance from the principal point).
std::vector<Eigen::Vector2d> ProjectedCentres(const std::vector<DcctFrame>& frames, double r, const Eigen::Matrix3d* K,
                                              const Eigen::Matrix4d* T) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& f : frames) {
    if (!K) {
      out.push_back(f.ellipse_centre);
      continue;
    }
    const double z = ApplyTransform(*T, f.centre_depth).z();
    const double pp[2] = {(*K)(0, 2), (*K)(1, 2)};
    Eigen::Vector2d xc;
    ProjectedCentre(f.ellipse_centre.data(), pp, z, r, xc.data());
    out.push_back(xc);
  }
  return out;
}

// Step 2: the DLT, once from the ellipse centres and once more from the projected centres it implies.
bool ClosedForm(const std::vector<DcctFrame>& frames, double r, Eigen::Matrix3d* K, Eigen::Matrix4d* T) {
  std::vector<Eigen::Vector3d> X;
  for (const auto& f : frames) X.push_back(f.centre_depth);
  if (!DecomposedDlt(X, ProjectedCentres(frames, r, nullptr, nullptr), K, T)) return false;
  const Eigen::Matrix3d K0 = *K;
  const Eigen::Matrix4d T0 = *T;
  return DecomposedDlt(X, ProjectedCentres(frames, r, &K0, &T0), K, T);
}

// The refinement's residuals of one ball: 2 of the centre's reprojection (px / sigma_c) and 6 of the
// normalised conics' difference (/ sigma_q), times the ball's weight. Parameters: colour k (fx fy cx
// cy), depth k, angle-axis and translation of T_left_ir.
struct DcctCost {
  const DcctFrame* f;
  double r, w, sigma_c, sigma_q;
  Eigen::Matrix3d N;  // pixels -> the ball's own coordinates (centred on its ellipse, scaled by its size)

  template <typename T>
  bool operator()(const T* rk, const T* dk, const T* aa, const T* t, T* res) const {
    std::vector<Eigen::Matrix<T, 3, 1>> pts;
    pts.reserve(f->depth_pixels.size());
    for (const auto& p : f->depth_pixels)
      pts.emplace_back(T(p.z()) * (T(p.x()) - dk[2]) / dk[0], T(p.z()) * (T(p.y()) - dk[3]) / dk[1], T(p.z()));
    Eigen::Matrix<T, 3, 1> cd;
    if (!SphereCentre(pts, r, 3, &cd)) return false;
    T c[3];
    ceres::AngleAxisRotatePoint(aa, cd.data(), c);
    for (int i = 0; i < 3; ++i) c[i] += t[i];
    if (!(c[2] > T(r))) return false;
    const T proj[2] = {rk[0] * c[0] / c[2] + rk[2], rk[1] * c[1] / c[2] + rk[3]};
    const T xe[2] = {T(f->ellipse_centre.x()), T(f->ellipse_centre.y())}, pp[2] = {rk[2], rk[3]};
    T xc[2];
    ProjectedCentre(xe, pp, c[2], T(r), xc);
    res[0] = T(w) * (proj[0] - xc[0]) / T(sigma_c);
    res[1] = T(w) * (proj[1] - xc[1]) / T(sigma_c);
    T E[9];
    SphereImageConic(rk, c, T(r), E);
    // In normalised pixels: E_n = N^-T E N^-1, then |E_n|_F = 1 (both conics alike).
    const Eigen::Matrix3d Ni = N.inverse();
    Eigen::Matrix<T, 3, 3> Em, Fm;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Em(i, j) = E[3 * i + j];
    Em = Ni.transpose().cast<T>() * Em * Ni.cast<T>();
    Em /= Em.norm();
    const Eigen::Matrix3d Fn0 = Ni.transpose() * f->conic * Ni;
    Fm = (Fn0 / Fn0.norm()).cast<T>();
    int k = 2;
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j) res[k++] = T(w) * (Em(i, j) - Fm(i, j)) / T(sigma_q);
    return true;
  }
};

struct Estimate {
  double rk[4], dk[4], aa[3], t[3];
};

double RobustRms(const std::vector<double>& v) {
  std::vector<double> a;
  for (double x : v) a.push_back(std::abs(x));
  if (a.empty()) return 0;
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  return 1.4826 * a[a.size() / 2];
}

// Step 3: two solves; the second with each residual type's scale estimated from the first's
// residuals (1.4826 MAD), so that the centres and the conics weigh by their own noise.
ceres::Solver::Summary Refine(const std::vector<DcctFrame>& frames, double r, const DcctOptions& o, Estimate* x, double* centre_rms,
                              double* conic_rms) {
  double mean_z = 0;
  for (const auto& f : frames) mean_z += f.centre_depth.z() / frames.size();
  double sigma_c = 0.5, sigma_q = 1e-3;
  ceres::Solver::Summary summary;
  for (int pass = 0; pass < 2; ++pass) {
    ceres::Problem problem;
    std::vector<const DcctCost*> costs;
    for (const auto& f : frames) {
      const double w = o.weight_by_distance ? mean_z / f.centre_depth.z() : 1.0;
      // Measured on dcct-spheres seed 1: with both conics in the image's own normalised pixels
      // (centre, half-width) the ellipse's size weighed next to nothing and the two focal lengths
      // drifted together, colour fx 8.7 px and depth fx 9.9 px off.
      Eigen::Matrix3d N = Eigen::Matrix3d::Identity();
      N(0, 0) = N(1, 1) = 1 / f.ellipse_radius_px;
      N(0, 2) = -f.ellipse_centre.x() / f.ellipse_radius_px, N(1, 2) = -f.ellipse_centre.y() / f.ellipse_radius_px;
      auto* cost = new DcctCost{&f, r, w, sigma_c, sigma_q, N};
      costs.push_back(cost);
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DcctCost, 8, 4, 4, 3, 3>(cost), nullptr, x->rk, x->dk, x->aa, x->t);
    }
    ceres::Solver::Options so;
    so.max_num_iterations = o.max_iterations;
    so.num_threads = std::max(1, o.threads);
    so.linear_solver_type = ceres::DENSE_QR;
    ceres::Solve(so, &problem, &summary);
    std::vector<double> rc, rq;
    for (const DcctCost* c : costs) {
      double res[8];
      if (!(*c)(x->rk, x->dk, x->aa, x->t, res)) continue;
      for (int i = 0; i < 2; ++i) rc.push_back(res[i] * c->sigma_c / c->w);
      for (int i = 2; i < 8; ++i) rq.push_back(res[i] * c->sigma_q / c->w);
    }
    *centre_rms = RobustRms(rc);
    *conic_rms = RobustRms(rq);
    if (*centre_rms > 0) sigma_c = *centre_rms;
    if (*conic_rms > 0) sigma_q = *conic_rms;
  }
  return summary;
}

RigCalibration Assemble(const CalibrationInput& in, const DcctOptions& o, const Estimate& x, const DepthCalibration& depth) {
  RigCalibration rig;
  const cv::Size cs = in.image_sizes.at(o.colour), ds = in.image_sizes.at(o.depth);
  rig.cameras[o.colour] = Camera::Make(CameraModelType::kPinhole, cs.width, cs.height, x.rk[0], x.rk[1], x.rk[2], x.rk[3], {0, 0, 0, 0, 0});
  rig.cameras[o.depth] = Camera::Make(CameraModelType::kPinhole, ds.width, ds.height, x.dk[0], x.dk[1], x.dk[2], x.dk[3], {0, 0, 0, 0, 0});
  rig.T_left_ir = MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(x.aa[0], x.aa[1], x.aa[2])), Eigen::Vector3d(x.t[0], x.t[1], x.t[2]));
  DepthCalibration d = depth;
  d.distortion_map = cv::Mat1f::zeros(ds.height, ds.width);
  rig.depth = d;
  rig.provenance["method"] = "dcct";
  rig.provenance["source"] = in.source;
  return rig;
}

Estimate FromCameras(const Eigen::Matrix3d& K, const Camera& depth_cam, const Eigen::Matrix4d& T) {
  Estimate x{};
  x.rk[0] = K(0, 0), x.rk[1] = K(1, 1), x.rk[2] = K(0, 2), x.rk[3] = K(1, 2);
  for (int i = 0; i < 4; ++i) x.dk[i] = depth_cam.params[i];
  const Eigen::AngleAxisd a(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
  const Eigen::Vector3d aa = a.angle() * a.axis();
  const Eigen::Vector3d t = T.topRightCorner<3, 1>();
  for (int i = 0; i < 3; ++i) x.aa[i] = aa(i), x.t[i] = t(i);
  return x;
}

}  // namespace

DcctResult RunDcct(const CalibrationInput& in, const DcctOptions& o) {
  const std::string& src = in.source;
  if (!(in.spec.sphere_radius_mm > 0)) throw Error(src, "DCCT needs a sphere target (no sphere frames in the input)");
  if (!in.HasCamera(o.colour) || !in.HasCamera(o.depth) || !in.spec.has_depth)
    throw Error(src, "DCCT needs a colour camera '" + o.colour + "', a depth camera '" + o.depth + "' and its depth maps");
  DcctResult out;
  std::ostringstream log;
  const Camera depth_start = StartDepthCamera(in, o.depth);
  // DCCT works on depth in mm. Raw Kinect disparity goes through the default disparity model from
  // the balls' own scales (disparity_start.h); DCCT keeps that conversion, rigcal's refinement
  // estimates it with the rest.
  DepthCalibration depth;
  depth.measurement = in.spec.depth;
  if (in.spec.depth.encoding != DepthEncoding::kDepthMm) {
    depth.model = DefaultDepthModelName(in.spec.depth.encoding);
    const DisparityStart ds = StartDisparityModel(in, depth_start, depth.Model());
    depth.params = ds.params;
    log << ds.log;
  }
  const DepthCorrector to_mm = depth.Corrector();
  out.frames = ExtractFrames(in, o, depth_start, in.spec.depth.encoding == DepthEncoding::kDepthMm ? nullptr : &to_mm, &out.problems);
  log << "dcct: " << out.frames.size() << " of " << in.sphere_depth.size() << " sphere frames have an outline ellipse and a ball in the depth map\n";
  if (static_cast<int>(out.frames.size()) < kMinFrames)
    throw Error(src, "DCCT needs at least " + std::to_string(kMinFrames) + " frames with the ball in both views, got " +
                         std::to_string(out.frames.size()));
  const double r = in.spec.sphere_radius_mm;
  Eigen::Matrix3d K;
  Eigen::Matrix4d T;
  if (!ClosedForm(out.frames, r, &K, &T)) throw Error(src, "DCCT's closed form failed: the ball centres are degenerate (e.g. on a plane)");
  Estimate x = FromCameras(K, depth_start, T);
  out.closed_form = Assemble(in, o, x, depth);
  log << "dcct: closed form colour f " << K(0, 0) << ", " << K(1, 1) << " c " << K(0, 2) << ", " << K(1, 2)
      << ", |t| " << T.topRightCorner<3, 1>().norm() << " mm\n";
  const ceres::Solver::Summary s = Refine(out.frames, r, o, &x, &out.centre_rms_px, &out.conic_rms);
  if (s.termination_type == ceres::FAILURE) throw Error(src, "DCCT's refinement failed: " + s.message);
  out.iterations = static_cast<int>(s.iterations.size());
  out.calib = Assemble(in, o, x, depth);
  log << "dcct: refined in " << out.iterations << " iterations (" << ceres::TerminationTypeToString(s.termination_type)
      << "), centre reprojection " << out.centre_rms_px << " px, conic difference " << out.conic_rms << "\n";
  out.log = log.str();
  return out;
}

}  // namespace rigcal
