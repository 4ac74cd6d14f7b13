#include "solver/staged/depth_only_start.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <glog/logging.h>
#include <opencv2/imgproc.hpp>

#include "io/error.h"
#include "residuals/rigid.h"
#include "residuals/statistics.h"

namespace rigcal {

bool IsDepthOnly(const CalibrationInput& in) {
  if (!in.HasCamera("ir") || !in.spec.has_depth) return false;
  for (const auto& ob : in.corners)
    if (ob.camera == "ir") return false;
  return true;
}

Camera StartingDepthCamera(const CalibrationInput& in, std::vector<std::string>* log) {
  const CameraSpec& spec = in.spec.cameras.at("ir");
  cv::Size size = in.image_sizes.count("ir") ? in.image_sizes.at("ir") : cv::Size();
  if ((size.width <= 0 || size.height <= 0) && !in.board_depth.empty()) {
    size = in.board_depth.front().second.size();
    log->push_back("depth only: cameras.ir has no width and height in dataset.yaml; the depth maps' size " +
                   std::to_string(size.width) + "x" + std::to_string(size.height) + " is taken");
  }
  if (size.width <= 0 || size.height <= 0)
    throw Error("the ir camera (depth only) has no size and there are no board depth maps: give cameras.ir.width and height in dataset.yaml");
  std::vector<double> distortion(NumIntrinsics(spec.model) - 4, 0.0);
  std::ostringstream s;
  Camera c;
  if (spec.camera_matrix.size() == 9) {
    const auto& K = spec.camera_matrix;
    c = Camera::Make(spec.model, size.width, size.height, K[0], K[4], K[2], K[5], distortion);
    s << "depth only: the ir camera starts from dataset.yaml's camera_matrix (f " << K[0] << ", " << K[4] << " px)";
  } else {
    const double f = 0.9 * size.width;
    c = Camera::Make(spec.model, size.width, size.height, f, f, (size.width - 1) / 2.0, (size.height - 1) / 2.0, distortion);
    s << "depth only: no cameras.ir.camera_matrix in dataset.yaml; the ir camera starts from f = 0.9 x width = " << f
      << " px at the image centre";
  }
  log->push_back(s.str());
  return c;
}

namespace {

// 3 robust sigmas (1.4826 x the median absolute value) of residuals, for the refits below.
double ThreeRobustSigmas(std::vector<double> r) {
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  return 3.0 * 1.4826 * r[r.size() / 2];
}

// y = a + b x by least squares over the points with use[i]; false below min_n points or without spread in x.
bool FitLine(const std::vector<double>& x, const std::vector<double>& y, const std::vector<char>& use, int min_n, double* a,
             double* b) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i)
    if (use[i]) n += 1, sx += x[i], sy += y[i], sxx += x[i] * x[i], sxy += x[i] * y[i];
  const double det = n * sxx - sx * sx;
  if (n < min_n || !(std::abs(det) > 1e-12 * n * sxx)) return false;
  *b = (n * sxy - sx * sy) / det;
  *a = (sy - *b * sx) / n;
  return true;
}

// How far T_ir_left leaves a left plane from the ir plane of the same board: along the ir plane's
// normal, and the angle between the normals.
struct PlaneGap {
  double dist_mm, angle_deg;
};
PlaneGap GapUnder(const Plane& left, const Plane& ir, const Eigen::Matrix4d& T_ir_left) {
  const double dist = std::abs(ir.d - left.d - ir.n.dot(T_ir_left.block<3, 1>(0, 3)));
  const double cos = std::clamp((T_ir_left.block<3, 3>(0, 0) * left.n).dot(ir.n), -1.0, 1.0);
  return {dist, std::acos(cos) * 180 / M_PI};
}

}  // namespace

cv::Mat1b BoardMask(const BoardSpec& board, const Camera& ir, const Eigen::Matrix4d& T_ir_board, double shrink,
                    double shift_u_px, double shift_v_px) {
  const int c = board.cols, r = board.rows;
  const Eigen::Vector3d centre = (board.Corner(0) + board.Corner(c * r - 1)) / 2;
  std::vector<cv::Point> poly;
  for (int i : {0, c - 1, c * r - 1, c * (r - 1)}) {
    Eigen::Vector2d px;
    if (!ir.Project(ApplyTransform(T_ir_board, centre + shrink * (board.Corner(i) - centre)), &px)) return cv::Mat1b();
    poly.emplace_back(static_cast<int>(std::lround(px.x() - shift_u_px)), static_cast<int>(std::lround(px.y() - shift_v_px)));
  }
  cv::Mat1b mask = cv::Mat1b::zeros(ir.height, ir.width);
  cv::fillConvexPoly(mask, poly, cv::Scalar(255));
  return mask;
}

Plane FitDepthPlane(const cv::Mat1w& raw, const Camera& ir, const DepthCalibration& depth, const cv::Mat1b& mask) {
  const DepthCorrector corrector = depth.Corrector();
  std::vector<Eigen::Vector3d> pts;
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) {
      if (!mask(v, u) || !depth.measurement.IsMeasurement(raw(v, u))) continue;
      double z;
      Eigen::Vector3d ray;
      if (!corrector.Corrected(0.0, depth.measurement.Value(raw(v, u)), &z) || !(z > 0)) continue;
      if (!ir.Unproject(Eigen::Vector2d(u + depth.shift_u_px, v + depth.shift_v_px), &ray) || !(ray.z() > 0)) continue;
      pts.push_back(z * ray / ray.z());
    }
  Plane f;
  if (pts.size() < 100 || !FitPlaneAlongRays(pts, &f)) return Plane();
  // One refit without the points beyond 3 robust sigmas (board edges, a hand, the background).
  std::vector<double> r;
  for (const auto& p : pts) r.push_back(std::abs(f.n.dot(p) - f.d));
  const double limit = std::max(ThreeRobustSigmas(r), 1e-6);
  std::vector<Eigen::Vector3d> kept;
  for (size_t i = 0; i < pts.size(); ++i)
    if (r[i] <= limit) kept.push_back(pts[i]);
  if (kept.size() < 100 || !FitPlaneAlongRays(kept, &f)) return Plane();
  return f;
}

int FitDisparityConstants(const CalibrationInput& in, const Camera& ir, const Eigen::Matrix4d& T_left_ir, double shift_u_px,
                          double shift_v_px, const std::map<std::string, Eigen::Matrix4d>& T_left_board, double* c0, double* c1) {
  const DepthMeasurement& m = in.spec.depth;
  std::vector<double> x, y;  // disparity, 1 / Z [1/m]
  std::vector<int> frame;    // the sample's frame
  int frames = 0;
  for (const auto& [stem, raw] : in.board_depth) {
    auto it = T_left_board.find(stem);
    if (it == T_left_board.end() || raw.cols != ir.width || raw.rows != ir.height) continue;
    const Eigen::Matrix4d T_ir_board = InverseTransform(T_left_ir) * it->second;
    const cv::Mat1b mask = BoardMask(in.spec.board, ir, T_ir_board, 0.8, shift_u_px, shift_v_px);
    if (mask.empty()) continue;
    const Eigen::Vector3d n = T_ir_board.block<3, 3>(0, 0).col(2), o = T_ir_board.block<3, 1>(0, 3);
    for (int v = 0; v < raw.rows; v += 2)
      for (int u = 0; u < raw.cols; u += 2) {
        if (!mask(v, u) || !m.IsMeasurement(raw(v, u))) continue;
        Eigen::Vector3d ray;
        if (!ir.Unproject(Eigen::Vector2d(u + shift_u_px, v + shift_v_px), &ray) || !(std::abs(n.dot(ray)) > 1e-9)) continue;
        const double z_mm = n.dot(o) / n.dot(ray) * ray.z();
        if (!(z_mm > 0)) continue;
        x.push_back(m.Value(raw(v, u)));
        y.push_back(1000.0 / z_mm);
        frame.push_back(frames);
      }
    ++frames;
  }
  // Robust first: one point per frame (its median disparity and median 1/Z, which a foreground
  // object over part of the board does not move), a line through them, the frames off it (a board
  // that moved between colour and depth) left out. Then every pixel near that line, twice.
  std::vector<std::vector<double>> fx(frames), fy(frames);
  for (size_t i = 0; i < x.size(); ++i) fx[frame[i]].push_back(x[i]), fy[frame[i]].push_back(y[i]);
  std::vector<double> mx, my;
  for (int f = 0; f < frames; ++f)
    if (fx[f].size() >= 20) mx.push_back(Median(fx[f])), my.push_back(Median(fy[f]));
  double a, b;
  std::vector<char> use(mx.size(), 1);
  if (!FitLine(mx, my, use, 3, &a, &b)) return 0;
  for (int round = 0; round < 2; ++round) {
    std::vector<double> r(mx.size());
    for (size_t i = 0; i < mx.size(); ++i) r[i] = std::abs(my[i] - (a + b * mx[i]));
    const double limit = std::max(ThreeRobustSigmas(r), 1e-6);
    for (size_t i = 0; i < mx.size(); ++i) use[i] = r[i] <= limit;
    if (!FitLine(mx, my, use, 3, &a, &b)) return 0;
  }
  std::vector<char> near(x.size(), 1);
  int kept = 0;
  for (int round = 0; round < 2; ++round) {
    std::vector<double> r(x.size());
    for (size_t i = 0; i < x.size(); ++i) r[i] = std::abs(y[i] - (a + b * x[i]));
    const double limit = std::max(ThreeRobustSigmas(r), 1e-9);
    kept = 0;
    for (size_t i = 0; i < x.size(); ++i) kept += (near[i] = r[i] <= limit);
    if (!FitLine(x, y, near, 100, &a, &b)) return 0;
  }
  *c0 = a, *c1 = b;
  return kept;
}

Eigen::Matrix4d LeftFromIrByPlanes(const std::vector<Plane>& left, const std::vector<Plane>& ir) {
  // p_ir = R p_left + t: n_ir = R n_left and d_ir = d_left + n_ir . t.
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero(), N = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < left.size(); ++i) H += left[i].n * ir[i].n.transpose(), N += ir[i].n * ir[i].n.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> spread(N);
  const double share = spread.eigenvalues()(0) / std::max(spread.eigenvalues().sum(), 1e-300);
  if (left.size() < 3 || !(share > 1e-3)) {
    std::ostringstream s;
    s << "depth only: the board planes' normals do not span three directions (" << left.size()
      << " planes, smallest share " << share << "); tilt the board to the sides and up and down";
    throw Error(s.str());
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixV() * svd.matrixU().transpose();
  if (R.determinant() < 0) {
    Eigen::Matrix3d V = svd.matrixV();
    V.col(2) = -V.col(2);
    R = V * svd.matrixU().transpose();
  }
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < left.size(); ++i) b += ir[i].n * (ir[i].d - left[i].d);
  const Eigen::Vector3d t = N.ldlt().solve(b);
  return InverseTransform(MakeTransform(R, t));
}

std::vector<int> ConsistentPlanes(const std::vector<Plane>& left, const std::vector<Plane>& ir, double angle_deg, double dist_mm) {
  const int n = static_cast<int>(left.size());
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  if (n < 4) return all;
  const double cos_limit = std::cos(angle_deg * M_PI / 180.0);
  std::vector<int> best;
  double best_sum = INFINITY;
  // All triples up to 40 pairs (9880); beyond, triples of a fixed stride through them (same answer
  // for the same input).
  const long triples = static_cast<long>(n) * (n - 1) * (n - 2) / 6;
  const long stride = std::max(1L, triples / 10000);
  long t = 0;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c, ++t) {
        if (t % stride != 0) continue;
        const Eigen::Matrix3d N = ir[a].n * ir[a].n.transpose() + ir[b].n * ir[b].n.transpose() + ir[c].n * ir[c].n.transpose();
        // Normals near one plane or one direction: a weak proposal (LeftFromIrByPlanes refuses < 1e-3).
        if (!(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(N, Eigen::EigenvaluesOnly).eigenvalues()(0) > 0.01 * N.trace())) continue;
        const Eigen::Matrix4d T = InverseTransform(LeftFromIrByPlanes({left[a], left[b], left[c]}, {ir[a], ir[b], ir[c]}));
        const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
        const Eigen::Vector3d tr = T.block<3, 1>(0, 3);
        std::vector<int> in;
        double sum = 0;
        for (int i = 0; i < n; ++i) {
          const double dist = std::abs(ir[i].d - left[i].d - ir[i].n.dot(tr));
          if ((R * left[i].n).dot(ir[i].n) >= cos_limit && dist <= dist_mm) in.push_back(i), sum += dist;
        }
        if (in.size() > best.size() || (in.size() == best.size() && sum < best_sum)) best = in, best_sum = sum;
      }
  return best.size() >= 3 ? best : all;
}

std::vector<std::string> RankByPlaneMisfit(const std::vector<Plane>& left, const std::vector<Plane>& ir,
                                           const std::vector<std::string>& stems, const Eigen::Matrix4d& T_left_ir) {
  const Eigen::Matrix4d T = InverseTransform(T_left_ir);
  std::vector<std::pair<double, size_t>> misfit;
  for (size_t i = 0; i < left.size(); ++i) {
    const PlaneGap g = GapUnder(left[i], ir[i], T);
    misfit.push_back({std::max(g.dist_mm / 10.0, g.angle_deg / 1.0), i});
  }
  std::stable_sort(misfit.begin(), misfit.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::string> out;
  for (const auto& m : misfit) {
    out.push_back(stems[m.second]);
    VLOG(1) << "depth only: board frame " << stems[m.second] << ": its plane's misfit at the start's transform " << m.first;
  }
  return out;
}

void DepthOnlyStart(const CalibrationInput& in, const std::map<std::string, Eigen::Matrix4d>& T_left_board,
                    RigCalibration* calib, std::vector<std::string>* log, std::vector<std::string>* disagreeing,
                    std::vector<std::string>* worst_first) {
  if (disagreeing) disagreeing->clear();
  if (worst_first) worst_first->clear();
  const Camera ir = StartingDepthCamera(in, log);
  DepthCalibration depth;
  depth.measurement = in.spec.depth;
  depth.params = depth.Model().Identity(depth.measurement.encoding);
  const bool disparity = depth.measurement.encoding == DepthEncoding::kKinectDisparity;
  Eigen::Matrix4d T_left_ir = Eigen::Matrix4d::Identity();  // the cameras are close: the first masks
  int usable = 0;
  for (const auto& [stem, raw] : in.board_depth) {
    if (raw.cols != ir.width || raw.rows != ir.height)
      throw Error("depth only: the depth map of frame " + stem + " is " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) +
                  " but cameras.ir is " + std::to_string(ir.width) + "x" + std::to_string(ir.height) +
                  " in dataset.yaml; a depth-only camera is the depth map's own");
    usable += T_left_board.count(stem) > 0;
  }
  if (usable < 3)
    throw Error("depth only: " + std::to_string(usable) + " board frames have both a board pose from the left corners and a depth map (" +
                std::to_string(in.board_depth.size()) + " board depth maps, " + std::to_string(T_left_board.size()) +
                " left poses); at least 3, at different tilts, are needed to know the depth camera");
  std::ostringstream s;
  // Alternating: (Kinect's c0, c1 along the board rays,) then the planes' transform; three rounds,
  // each with the masks of the transform before (a first transform off by centimetres still finds
  // board pixels: the masks are the inner corners' quadrilateral shrunk to 80%).
  for (int pass = 0; pass < 3; ++pass) {
    if (disparity) {
      double& c0 = depth.params[3];
      double& c1 = depth.params[4];
      if (FitDisparityConstants(in, ir, T_left_ir, 0.0, 0.0, T_left_board, &c0, &c1) == 0)
        throw Error("depth only: too few board pixels with disparity to fit c0, c1 (" + std::to_string(in.board_depth.size()) +
                    " board depth maps)");
    }
    std::vector<Plane> pl, pi;
    std::vector<std::string> stems;
    for (const auto& [stem, raw] : in.board_depth) {
      auto it = T_left_board.find(stem);
      if (it == T_left_board.end() || raw.cols != ir.width || raw.rows != ir.height) continue;
      const cv::Mat1b mask = BoardMask(in.spec.board, ir, InverseTransform(T_left_ir) * it->second, 0.8, 0.0, 0.0);
      if (mask.empty()) continue;
      const Plane f = FitDepthPlane(raw, ir, depth, mask);
      if (f.points == 0) {
        if (pass == 2) log->push_back("depth only: depth of frame " + stem + ": fewer than 100 pixels with depth where the board is; not used for the start");
        continue;
      }
      Plane l;
      l.n = it->second.block<3, 3>(0, 0).col(2);
      l.d = l.n.dot(it->second.block<3, 1>(0, 3));
      if (l.d < 0) l.n = -l.n, l.d = -l.d;
      pl.push_back(l), pi.push_back(f), stems.push_back(stem);
    }
    // Pairs no common transform explains first (planes through board and background): 3 deg and
    // 30 mm are loose for a start (the fitted planes agree to 0.5 deg and a few mm) and tight for a
    // plane that mixes two surfaces.
    const std::vector<Plane> all_left = pl, all_ir = pi;
    const std::vector<std::string> all_stems = stems;
    const std::vector<int> keep = ConsistentPlanes(pl, pi, 3.0, 30.0);
    if (keep.size() < pl.size()) {
      std::vector<Plane> kl, ki;
      std::vector<std::string> ks;
      std::vector<char> kept(pl.size(), 0);
      for (int i : keep) kl.push_back(pl[i]), ki.push_back(pi[i]), ks.push_back(stems[i]), kept[i] = 1;
      if (pass == 2)
        for (size_t i = 0; i < pl.size(); ++i)
          if (!kept[i]) {
            log->push_back("depth only: the depth of board frame " + stems[i] + " fits no common transform with the others; left out of the start");
            if (disagreeing) disagreeing->push_back(stems[i]);
          }
      pl = kl, pi = ki, stems = ks;
    }
    T_left_ir = LeftFromIrByPlanes(pl, pi);
    // Boards whose depth disagrees with the rest (moved between colour and depth, a person in
    // front): planes off the fit by more than 3 robust sigmas (and 10 mm or 1 deg) are left out.
    std::vector<std::string> dropped;
    for (int round = 0; round < 2 && pl.size() > 3; ++round) {
      const Eigen::Matrix4d T = InverseTransform(T_left_ir);
      std::vector<double> dist(pl.size()), ang(pl.size());
      for (size_t i = 0; i < pl.size(); ++i) {
        const PlaneGap g = GapUnder(pl[i], pi[i], T);
        dist[i] = g.dist_mm, ang[i] = g.angle_deg;
      }
      const double dl = std::max(ThreeRobustSigmas(dist), 10.0), al = std::max(ThreeRobustSigmas(ang), 1.0);
      std::vector<Plane> kl, ki;
      std::vector<std::string> ks;
      for (size_t i = 0; i < pl.size(); ++i) {
        if (dist[i] <= dl && ang[i] <= al) kl.push_back(pl[i]), ki.push_back(pi[i]), ks.push_back(stems[i]);
        else dropped.push_back(stems[i]);
      }
      if (kl.size() == pl.size() || kl.size() < 3) break;
      pl = kl, pi = ki, stems = ks;
      T_left_ir = LeftFromIrByPlanes(pl, pi);
    }
    if (pass == 2 && !dropped.empty()) {
      if (disagreeing) disagreeing->insert(disagreeing->end(), dropped.begin(), dropped.end());
      std::string names;
      for (const auto& d : dropped) names += (names.empty() ? "" : ", ") + d;
      log->push_back("depth only: the depth of board frames " + names + " disagrees with the other frames' planes; left out of the start");
    }
    if (pass == 2 && worst_first) *worst_first = RankByPlaneMisfit(all_left, all_ir, all_stems, T_left_ir);
    if (pass == 2) {
      s << "depth only: T_left_ir from " << pl.size() << " board planes (translation " << T_left_ir.block<3, 1>(0, 3).norm() << " mm)";
      if (disparity) s << ", Kinect c0 " << depth.params[3] << ", c1 " << depth.params[4] << " along the board rays";
    }
  }
  log->push_back(s.str());
  calib->cameras["ir"] = ir;
  calib->T_left_ir = T_left_ir;
}

}  // namespace rigcal
