#include "solver/evaluate/check.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "io/depth_rays.h"
#include "io/error.h"
#include "residuals/geometry.h"
#include "residuals/rigid.h"
#include "residuals/statistics.h"
#include "solver/apply/apply.h"
#include "solver/evaluate/registration_sigmas.h"
#include "solver/staged/depth_only_start.h"

namespace rigcal {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// A pose perturbed on the left: [R(w) | t] T, with delta = (w [rad], t [mm]).
Eigen::Matrix4d Perturb(const Eigen::Matrix4d& T, const Vector6d& delta) {
  Eigen::Matrix4d D = Eigen::Matrix4d::Identity();
  const Eigen::Vector3d w = delta.head<3>();
  if (w.norm() > 0) D.block<3, 3>(0, 0) = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  D.block<3, 1>(0, 3) = delta.tail<3>();
  return D * T;
}

// The board's corners in `cam` for the pose T_B_A Exp(delta) T_A_board (A: the camera the pose is
// from; B = A when T_B_A is the identity). False when a corner does not project.
bool Project(const Camera& cam, const BoardSpec& board, const Eigen::Matrix4d& T_B_A, const Eigen::Matrix4d& T_A_board,
             const Vector6d& delta, Eigen::VectorXd* px) {
  const Eigen::Matrix4d T = T_B_A * Perturb(T_A_board, delta);
  px->resize(2 * board.NumCorners());
  for (int i = 0; i < board.NumCorners(); ++i) {
    const Eigen::Vector3d X = T.block<3, 3>(0, 0) * board.Corner(i) + T.block<3, 1>(0, 3);
    Eigen::Vector2d p;
    if (!(X.z() > 0) || !cam.Project(X, &p)) return false;
    px->segment<2>(2 * i) = p;
  }
  return true;
}

// d(projections) / d(delta) by central differences (steps 1e-7 rad, 1e-4 mm).
bool Jacobian(const Camera& cam, const BoardSpec& board, const Eigen::Matrix4d& T_B_A, const Eigen::Matrix4d& T_A_board,
              Eigen::MatrixXd* J) {
  J->resize(2 * board.NumCorners(), 6);
  for (int k = 0; k < 6; ++k) {
    Vector6d d = Vector6d::Zero();
    d[k] = k < 3 ? 1e-7 : 1e-4;
    Eigen::VectorXd plus, minus;
    if (!Project(cam, board, T_B_A, T_A_board, d, &plus) || !Project(cam, board, T_B_A, T_A_board, -d, &minus)) return false;
    J->col(k) = (plus - minus) / (2 * d[k]);
  }
  return true;
}

struct PoseFit {
  Eigen::Matrix4d T_cam_board;
  Matrix6d cov;     // of delta
  double sigma_px;  // corner noise per coordinate, from the fit's residuals (6 dof taken off)
};

// PnP, then Gauss-Newton in pixels, so that the pose's covariance is the one of a pixel fit.
bool FitPose(const Camera& cam, const BoardSpec& board, const std::vector<Eigen::Vector2d>& pts, PoseFit* fit) {
  if (!BoardPoseFromCorners(cam, board, pts, &fit->T_cam_board)) return false;
  Eigen::VectorXd obs(2 * pts.size());
  for (size_t i = 0; i < pts.size(); ++i) obs.segment<2>(2 * i) = pts[i];
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  Eigen::MatrixXd J;
  Eigen::VectorXd px;
  for (int it = 0; it < 5; ++it) {
    if (!Jacobian(cam, board, I, fit->T_cam_board, &J) || !Project(cam, board, I, fit->T_cam_board, Vector6d::Zero(), &px))
      return false;
    const Vector6d step = (J.transpose() * J).ldlt().solve(J.transpose() * (obs - px));
    fit->T_cam_board = Perturb(fit->T_cam_board, step);
    if (step.norm() < 1e-12) break;
  }
  if (!Jacobian(cam, board, I, fit->T_cam_board, &J) || !Project(cam, board, I, fit->T_cam_board, Vector6d::Zero(), &px))
    return false;
  const int dof = static_cast<int>(obs.size()) - 6;
  fit->sigma_px = std::sqrt((obs - px).squaredNorm() / dof);
  fit->cov = fit->sigma_px * fit->sigma_px * (J.transpose() * J).inverse();
  return fit->cov.allFinite();
}

// Pose fits of every complete board view, by camera and stem.
std::map<std::string, std::map<std::string, PoseFit>> FitPoses(const CalibrationInput& in, const RigCalibration& calib,
                                                               std::vector<std::string>* log) {
  std::map<std::string, std::map<std::string, PoseFit>> fits;
  for (const CornerObservation& c : in.corners) {
    if (!calib.Has(c.camera)) continue;
    PoseFit f;
    if (FitPose(calib.cameras.at(c.camera), in.spec.board, c.points, &f))
      fits[c.camera][c.stem] = f;
    else
      log->push_back(c.camera + " " + c.stem + ": no board pose from its corners through the calibration (not judged)");
  }
  return fits;
}

void CheckCornerTransfers(const CalibrationInput& in, const RigCalibration& calib,
                          const std::map<std::string, std::map<std::string, PoseFit>>& fits, CheckResult* res) {
  for (const auto& [from, from_fits] : fits) {
    for (const auto& [to, to_fits] : fits) {
      if (from == to) continue;
      const Eigen::Matrix4d T_to_from = calib.CameraFromLeft(to) * InverseTransform(calib.CameraFromLeft(from));
      for (const auto& [stem, f] : from_fits) {
        if (!to_fits.count(stem)) continue;
        const CornerObservation* obs = in.Find(to, stem);
        Eigen::VectorXd px;
        Eigen::MatrixXd J;
        if (!Project(calib.cameras.at(to), in.spec.board, T_to_from, f.T_cam_board, Vector6d::Zero(), &px) ||
            !Jacobian(calib.cameras.at(to), in.spec.board, T_to_from, f.T_cam_board, &J)) {
          res->log.push_back(from + " -> " + to + " " + stem + ": the board does not project into " + to + " (not judged)");
          continue;
        }
        CornerTransfer t;
        t.stem = stem, t.from = from, t.to = to, t.corners = static_cast<int>(obs->points.size());
        double sq = 0;
        for (size_t i = 0; i < obs->points.size(); ++i) sq += (obs->points[i] - px.segment<2>(2 * i)).squaredNorm();
        t.rms_px = std::sqrt(sq / t.corners);
        const double sigma_to = to_fits.at(stem).sigma_px;
        t.predicted_px = std::sqrt(2 * sigma_to * sigma_to + (J * f.cov * J.transpose()).trace() / t.corners);
        res->corners.push_back(t);
      }
    }
  }
}

// What one depth frame's pixels say against a plane: the residuals Z - plane(ray) at every step-th
// pixel with a measurement, and the noise from the differences of residuals 8 px apart (DifferenceNoise).
struct DepthResiduals {
  std::vector<double> r, z;
  std::vector<Eigen::Vector3d> rays;
  std::vector<cv::Point> where;  // the pixel of each residual
  double noise_mm = NAN;
};

// The standard error of the mean of `d.r` when the residuals are correlated over the image (a real
// sensor's are): from the scatter of the means of a 4 x 4 grid of blocks over the pixels' bounding box
// (blocks of 20 pixels or more; batch means). NaN with fewer than 4 such blocks.
double BlockMeansStandardError(const DepthResiduals& d) {
  if (d.where.empty()) return NAN;
  int u0 = d.where[0].x, u1 = u0, v0 = d.where[0].y, v1 = v0;
  for (const auto& p : d.where) u0 = std::min(u0, p.x), u1 = std::max(u1, p.x), v0 = std::min(v0, p.y), v1 = std::max(v1, p.y);
  constexpr int kCells = 4;
  std::vector<double> sum(kCells * kCells, 0.0);
  std::vector<int> n(kCells * kCells, 0);
  for (size_t i = 0; i < d.r.size(); ++i) {
    const int cx = std::min(kCells - 1, (d.where[i].x - u0) * kCells / std::max(1, u1 - u0 + 1));
    const int cy = std::min(kCells - 1, (d.where[i].y - v0) * kCells / std::max(1, v1 - v0 + 1));
    sum[cy * kCells + cx] += d.r[i], ++n[cy * kCells + cx];
  }
  std::vector<double> means;
  for (int k = 0; k < kCells * kCells; ++k)
    if (n[k] >= 20) means.push_back(sum[k] / n[k]);
  if (means.size() < 4) return NAN;
  double m = 0, s2 = 0;
  for (double x : means) m += x;
  m /= means.size();
  for (double x : means) s2 += (x - m) * (x - m);
  return std::sqrt(s2 / (means.size() - 1) / means.size());
}

// The depth noise from differences of residuals `lag` px apart along rows: their standard deviation
// within the 1st-99th percentiles (over 0.9346, a normal's there) over sqrt 2. Not the MAD: a
// quantised map (Kinect disparity, whole mm) has mostly zero differences between neighbours, and
// on kinect-v1-xw1120's walls the MAD was 0.03-0.05 disparity units where the differences' standard
// deviation is 0.27-0.36. Not neighbours: a structured-light sensor's errors are correlated over its
// matching window; those walls' differences grow from 0.27-0.36 units at 1 px to 0.49-0.69 at 8 px and
// 0.53-0.74 at 12, more slowly beyond (docs/check.md, "What is measured").
double DifferenceNoise(std::vector<double> diffs) { return TrimmedStandardDeviation(&diffs) / std::sqrt(2.0); }

DepthResiduals Residuals(const cv::Mat1f& z_mm, const cv::Mat3d& rays, const Plane& plane, const cv::Mat1b& mask, int step) {
  DepthResiduals out;
  std::vector<double> diffs, row;
  // The lag of the noise's differences: 8 px of a 640 px wide map (the shoulder above), at least one step.
  const int lag = std::max(1, static_cast<int>(std::lround(z_mm.cols / 80.0 / step)));
  for (int v = 0; v < z_mm.rows; v += step) {
    row.clear();
    for (int u = 0; u < z_mm.cols; u += step) {
      row.push_back(NAN);
      const cv::Vec3d& q = rays(v, u);
      const bool use = (mask.empty() || mask(v, u)) && z_mm(v, u) > 0 && std::isfinite(q[0]);
      if (!use) continue;
      const Eigen::Vector3d ray(q[0], q[1], q[2]);
      const double r = z_mm(v, u) - plane.DepthAlongRay(ray);
      if (!std::isfinite(r)) continue;
      row.back() = r;
      const size_t j = row.size() - 1;
      if (j >= static_cast<size_t>(lag) && std::isfinite(row[j - lag])) diffs.push_back(r - row[j - lag]);
      out.r.push_back(r);
      out.z.push_back(z_mm(v, u));
      out.rays.push_back(ray);
      out.where.emplace_back(u, v);
    }
  }
  out.noise_mm = DifferenceNoise(std::move(diffs));
  return out;
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / v.size();
}

double Rms(const std::vector<double>& v, double about = 0) {
  double s = 0;
  for (double x : v) s += (x - about) * (x - about);
  return v.empty() ? NAN : std::sqrt(s / v.size());
}

// The board plane in the ir frame from a pose in left, and d(mean plane depth over `rays`) / d(delta)
// of that pose (central differences on up to 200 of the rays).
Plane BoardPlane(const Eigen::Matrix4d& T_ir_board) {
  Plane p;
  p.n = T_ir_board.block<3, 1>(0, 2);
  p.d = p.n.dot(T_ir_board.block<3, 1>(0, 3));
  if (p.d < 0) p.n = -p.n, p.d = -p.d;
  return p;
}

Vector6d MeanDepthGradient(const Eigen::Matrix4d& T_ir_left, const Eigen::Matrix4d& T_left_board, const std::vector<Eigen::Vector3d>& rays) {
  const size_t stride = std::max<size_t>(1, rays.size() / 200);
  auto mean_depth = [&](const Vector6d& d) {
    const Plane p = BoardPlane(T_ir_left * Perturb(T_left_board, d));
    double s = 0;
    int n = 0;
    for (size_t i = 0; i < rays.size(); i += stride, ++n) s += p.DepthAlongRay(rays[i]);
    return s / n;
  };
  Vector6d g;
  for (int k = 0; k < 6; ++k) {
    Vector6d d = Vector6d::Zero();
    d[k] = k < 3 ? 1e-7 : 1e-4;
    g[k] = (mean_depth(d) - mean_depth(-d)) / (2 * d[k]);
  }
  return g;
}

// Every board corner in the depth image (depth pixel = ir pixel - shift), in front of the camera.
bool BoardInDepthView(const BoardSpec& board, const Camera& ir, const Eigen::Matrix4d& T_ir_board, const DepthCalibration& depth) {
  for (int i = 0; i < board.NumCorners(); ++i) {
    const Eigen::Vector3d X = T_ir_board.block<3, 3>(0, 0) * board.Corner(i) + T_ir_board.block<3, 1>(0, 3);
    Eigen::Vector2d p;
    if (!(X.z() > 0) || !ir.Project(X, &p)) return false;
    p -= Eigen::Vector2d(depth.shift_u_px, depth.shift_v_px);
    if (!ir.InImage(p, 2.0)) return false;
  }
  return true;
}

struct DepthMaps {
  cv::Mat1f raw, corrected;  // mm; raw: the depth model without its spatial pattern
};

DepthMaps Convert(const RigCalibration& calib, const cv::Mat1w& raw) {
  DepthCalibration plain = *calib.depth;
  plain.distortion_map.release();
  return {CorrectedDepthMm(plain, raw), CorrectedDepthMm(*calib.depth, raw)};
}

// The calibration moved along one sigma direction of what moves the sensor's registration, with its
// depth rays (RegistrationSigmaDirections).
struct SigmaDirection {
  RigCalibration calib;
  cv::Mat3d rays;
};

std::vector<SigmaDirection> SigmaDirections(const RigCalibration& calib, cv::Size size, int threads, std::vector<std::string>* log) {
  std::string note;
  std::vector<SigmaDirection> out;
  for (RigCalibration& c : RegistrationSigmaDirections(calib, &note))
    out.push_back({c, DepthRayMap(c.cameras.at("ir"), size, c.depth->shift_u_px, c.depth->shift_v_px, threads)});
  if (!note.empty()) log->push_back("depth boards: " + note);
  return out;
}

void CheckBoardDepth(const CalibrationInput& in, const RigCalibration& calib, const std::map<std::string, PoseFit>& left,
                     const cv::Mat3d& rays, const std::vector<SigmaDirection>& dirs, int step, CheckResult* res) {
  const Camera& ir = calib.cameras.at("ir");
  const Eigen::Matrix4d T_ir_left = calib.CameraFromLeft("ir");
  for (const auto& [stem, raw] : in.board_depth) {
    if (!left.count(stem)) continue;
    const PoseFit& f = left.at(stem);
    const Eigen::Matrix4d T_ir_board = T_ir_left * f.T_cam_board;
    if (!BoardInDepthView(in.spec.board, ir, T_ir_board, *calib.depth) || raw.size() != rays.size()) {
      res->log.push_back("depth " + stem + ": the board (from the left corners) is not wholly in the depth view (not judged)");
      continue;
    }
    const cv::Mat1b mask = BoardMask(in.spec.board, ir, T_ir_board, 0.9, calib.depth->shift_u_px, calib.depth->shift_v_px);
    const DepthMaps maps = Convert(calib, raw);
    const Plane plane = BoardPlane(T_ir_board);
    const DepthResiduals c = Residuals(maps.corrected, rays, plane, mask, step), r = Residuals(maps.raw, rays, plane, mask, step);
    if (c.r.size() < 100 || !std::isfinite(c.noise_mm)) {
      res->log.push_back("depth " + stem + ": " + std::to_string(c.r.size()) + " depth pixels on the board, at least 100 are needed (not judged)");
      continue;
    }
    DepthFrameCheck d;
    d.stem = stem, d.kind = "board", d.points = static_cast<int>(c.r.size());
    d.z_mm = Mean(c.z);
    d.raw_mean_mm = Mean(r.r), d.raw_rms_mm = Rms(r.r);
    d.mean_mm = Mean(c.r), d.rms_mm = Rms(c.r);
    d.noise_mm = c.noise_mm;
    const Vector6d g = MeanDepthGradient(T_ir_left, f.T_cam_board, c.rays);
    // The mean's uncertainty from the depth: independent pixels' noise, or the block means' scatter
    // when that is larger (a real sensor's errors are correlated over the image: on
    // kinect-v1-xw1120 the independent figure made the published calibration's ratio 5.0).
    const double independent = d.noise_mm / std::sqrt(static_cast<double>(d.points));
    const double blocks = BlockMeansStandardError(c);
    const double depth_se = std::isfinite(blocks) ? std::max(independent, blocks) : independent;
    // The calibration's own uncertainty (T_left_ir, the shift, the IR camera, the depth model): the mean
    // again along each of its sigma directions, the changes summed in squares. On kinect-v1-xw1120
    // calibrated from its even frames (T_left_ir's sigma 13 mm across the view) they move the odd
    // boards' means by 9.4-14.7 mm, where the means are 0.26-6.8 mm off (docs/check.md, "Measured").
    double c2 = 0;
    for (const SigmaDirection& k : dirs) {
      // A direction that moves the depth model corrects the raw map anew.
      const bool model_moved = k.calib.depth->params != calib.depth->params;
      const cv::Mat1f moved = model_moved ? CorrectedDepthMm(*k.calib.depth, raw) : maps.corrected;
      const DepthResiduals ck = Residuals(moved, k.rays, BoardPlane(k.calib.CameraFromLeft("ir") * f.T_cam_board), mask, step);
      if (ck.r.size() * 2 >= c.r.size()) c2 += std::pow(Mean(ck.r) - d.mean_mm, 2);
    }
    d.calibration_mm = std::sqrt(c2);
    d.predicted_mm = std::sqrt(g.dot(f.cov * g) + depth_se * depth_se + c2);
    res->depth.push_back(d);
  }
}

void CheckWallDepth(const CalibrationInput& in, const RigCalibration& calib, const cv::Mat3d& rays, int step, CheckResult* res) {
  for (const auto& [stem, raw] : in.wall_depth) {
    if (raw.size() != rays.size()) continue;
    const DepthMaps maps = Convert(calib, raw);
    DepthFrameCheck d;
    d.stem = stem, d.kind = "wall";
    DepthResiduals fits[2];
    for (int k = 0; k < 2; ++k) {
      const cv::Mat1f& z = k == 0 ? maps.raw : maps.corrected;
      std::vector<Eigen::Vector3d> pts;
      for (int v = 0; v < z.rows; v += step)
        for (int u = 0; u < z.cols; u += step)
          if (z(v, u) > 0 && std::isfinite(rays(v, u)[0])) pts.emplace_back(Eigen::Vector3d(rays(v, u)[0], rays(v, u)[1], 1.0) * z(v, u));
      Plane plane;
      if (!FitPlane(pts, &plane, 3.0)) break;
      fits[k] = Residuals(z, rays, plane, cv::Mat1b(), step);
    }
    if (fits[1].r.size() < 100 || !std::isfinite(fits[1].noise_mm)) {
      res->log.push_back("wall " + stem + ": too few depth pixels for a plane (not judged)");
      continue;
    }
    d.points = static_cast<int>(fits[1].r.size());
    d.z_mm = Mean(fits[1].z);
    d.raw_mean_mm = Mean(fits[0].r), d.raw_rms_mm = Rms(fits[0].r, d.raw_mean_mm);
    d.mean_mm = Mean(fits[1].r), d.rms_mm = Rms(fits[1].r, d.mean_mm);
    d.noise_mm = d.predicted_mm = fits[1].noise_mm;
    res->depth.push_back(d);
  }
}

constexpr double kMaxAllowance = 1.0;  // a group's limit is at most 1 + this
constexpr double kFarFrame = 3.0;      // frames beyond this ratio are named

// Pooled ratio of a group, its limit and its worst frame. The limit allows the tolerance or 4 standard
// errors of the mean of the frames' ratios, whichever is larger (few frames judge loosely).
void AddVerdict(const std::string& group, const std::vector<std::pair<std::string, double>>& ratios, double tolerance,
                CheckResult* res) {
  if (ratios.empty()) return;
  CheckVerdict v;
  v.group = group;
  v.frames = static_cast<int>(ratios.size());
  double sq = 0, sum = 0;
  const std::pair<std::string, double>* worst = &ratios[0];
  for (const auto& r : ratios) {
    sq += r.second * r.second, sum += r.second;
    if (r.second > worst->second) worst = &r;
  }
  const double n = static_cast<double>(ratios.size()), mean = sum / n;
  const double sd = n > 1 ? std::sqrt(std::max(0.0, (sq - n * mean * mean) / (n - 1))) : 1.0;
  v.ratio = std::sqrt(sq / n);
  // At most 2: the frames' own spread must not excuse the disagreement it is made of (a calibration
  // 170 mm off on Herrera's sample got "ratio 369.8, limit 472.2: consistent").
  v.limit = 1 + std::min(kMaxAllowance, std::max(tolerance, 4 * sd / std::sqrt(n)));
  v.consistent = v.ratio <= v.limit;
  std::ostringstream w;
  w.precision(3);
  w << worst->first << " (" << worst->second << ")";
  v.worst = w.str();
  for (const auto& r : ratios)
    if (r.second > kFarFrame) {
      std::ostringstream f;
      f.precision(3);
      f << r.first << " (" << r.second << ")";
      v.far_frames.push_back(f.str());
    }
  res->verdicts.push_back(v);
}

void Verdicts(const CheckOptions& o, CheckResult* res) {
  std::map<std::string, std::vector<std::pair<std::string, double>>> corner_groups;
  for (const auto& t : res->corners) {
    const std::string pair = std::min(t.from, t.to) + "-" + std::max(t.from, t.to);
    corner_groups["corners " + pair].push_back({t.stem + " " + t.from + "->" + t.to, t.rms_px / t.predicted_px});
  }
  for (const auto& [group, ratios] : corner_groups) AddVerdict(group, ratios, o.tolerance, res);
  std::vector<std::pair<std::string, double>> boards, walls;
  for (const auto& d : res->depth)
    (d.kind == "board" ? boards : walls).push_back({d.stem, (d.kind == "board" ? std::abs(d.mean_mm) : d.rms_mm) / d.predicted_mm});
  AddVerdict("depth boards (mean against the board plane)", boards, o.tolerance, res);
  AddVerdict("depth walls (spread about the wall's plane)", walls, o.tolerance, res);
}

void CheckFit(const CalibrationInput& in, const RigCalibration& calib) {
  for (const auto& [name, size] : in.image_sizes) {
    if (!calib.Has(name)) throw Error("the dataset has a " + name + " camera, the calibration has none");
    const Camera& c = calib.cameras.at(name);
    if (c.width != size.width || c.height != size.height)
      throw Error("the calibration's " + name + " is " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                  " px, the dataset's images are " + std::to_string(size.width) + "x" + std::to_string(size.height));
  }
}

}  // namespace

bool CheckResult::Consistent() const {
  return std::all_of(verdicts.begin(), verdicts.end(), [](const CheckVerdict& v) { return v.consistent; });
}

CheckResult CheckCalibration(const CalibrationInput& in, const RigCalibration& calib, const CheckOptions& o) {
  if (const std::string p = calib.Validate(); !p.empty()) throw Error("the calibration: " + p);
  CheckFit(in, calib);
  CheckResult res;
  const auto fits = FitPoses(in, calib, &res.log);
  CheckCornerTransfers(in, calib, fits, &res);
  const bool depth = in.spec.has_depth && calib.depth && calib.Has("ir") && fits.count("left");
  if (in.spec.has_depth && !calib.depth) res.log.push_back("the calibration has no depth model: depth is not judged");
  if (depth) {
    const cv::Size size(calib.cameras.at("ir").width, calib.cameras.at("ir").height);
    const cv::Mat3d rays = DepthRayMap(calib.cameras.at("ir"), size, calib.depth->shift_u_px, calib.depth->shift_v_px, o.threads);
    const std::vector<SigmaDirection> dirs = in.board_depth.empty() ? std::vector<SigmaDirection>() : SigmaDirections(calib, size, o.threads, &res.log);
    CheckBoardDepth(in, calib, fits.at("left"), rays, dirs, o.depth_step_px, &res);
    CheckWallDepth(in, calib, rays, o.depth_step_px, &res);
  }
  try {
    Table1Geometry(calib, in, &res.table1);
  } catch (const std::exception& e) {
    res.log.push_back(std::string("Table 1 figures: ") + e.what());
  }
  Verdicts(o, &res);
  if (res.verdicts.empty()) throw Error("nothing to judge: no board seen by two cameras of the calibration, and no depth frame");
  return res;
}

}  // namespace rigcal

namespace rigcal {

std::string CheckReport(const CheckResult& r, const std::string& calib_path, const std::string& dataset) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  s << "# rigcal check\n\nCalibration `" << calib_path << "` on `" << dataset << "`: "
    << (r.Consistent() ? "**consistent**" : "**inconsistent**") << " (docs/check.md says what each figure means).\n\n"
    << "| group | frames | ratio (measured / predicted) | limit | verdict | largest |\n|---|---|---|---|---|---|\n";
  for (const auto& v : r.verdicts)
    s << "| " << v.group << " | " << v.frames << " | " << v.ratio << " | " << v.limit << " | "
      << (v.consistent ? "consistent" : "**inconsistent**") << " | " << v.worst << " |\n";
  for (const auto& v : r.verdicts)
    if (!v.far_frames.empty()) {
      s << "\n" << v.group << ": frames beyond 3 times their prediction:";
      for (const auto& f : v.far_frames) s << " " << f;
      s << "\n";
    }
  if (r.table1.delta_lri == r.table1.delta_lri || r.table1.delta_y == r.table1.delta_y)
    s << "\nThe paper's Table 1 figures on this data: Delta_LRI " << r.table1.delta_lri << " px, Delta_||y " << r.table1.delta_y << " px.\n";
  if (!r.corners.empty()) {
    s << "\n## Corners carried across cameras\n\n| frame | from | to | corners | RMS [px] | predicted [px] |\n|---|---|---|---|---|---|\n";
    for (const auto& t : r.corners)
      s << "| " << t.stem << " | " << t.from << " | " << t.to << " | " << t.corners << " | " << t.rms_px << " | " << t.predicted_px << " |\n";
  }
  if (!r.depth.empty()) {
    s << "\n## Depth\n\nBoards: depth minus the board plane from the colour corners; walls: depth about the wall's own plane.\n"
      << "Raw: the depth model without its spatial pattern D.\n\n"
      << "| frame | kind | pixels | Z [mm] | raw mean | raw RMS | mean | RMS | noise | calibration | predicted |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& d : r.depth)
      s << "| " << d.stem << " | " << d.kind << " | " << d.points << " | " << d.z_mm << " | " << d.raw_mean_mm << " | " << d.raw_rms_mm
        << " | " << d.mean_mm << " | " << d.rms_mm << " | " << d.noise_mm << " | " << d.calibration_mm << " | " << d.predicted_mm << " |\n";
  }
  if (!r.log.empty()) {
    s << "\n## Not judged\n\n";
    for (const auto& l : r.log) s << "- " << l << "\n";
  }
  return s.str();
}

Plot DepthAgainstDistancePlot(const std::vector<DepthFrameCheck>& frames, const std::string& title) {
  Plot p = Plot::SvgPoints("depth_vs_distance", title, "mean depth of the frame [mm]", "RMS [mm]");
  std::map<std::string, Plot::Series> series;  // boards then walls, raw before corrected
  for (const auto& d : frames)
    for (const bool raw : {true, false}) {
      Plot::Series& s = series[d.kind + (raw ? " 0" : " 1")];
      s.label = d.kind + (raw ? "s, raw (no D)" : "s, corrected");
      s.x.push_back(d.z_mm);
      s.mean.push_back(raw ? d.raw_rms_mm : d.rms_mm);
    }
  for (const auto& [key, s] : series) p.series.push_back(s);
  return p;
}

}  // namespace rigcal
