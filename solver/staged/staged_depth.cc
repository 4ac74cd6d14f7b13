// Section 5 of the paper: the depth image's horizontal shift, the wall plane fits, f(Z) = W0 + W1 Z
// + W2 Z^2 fitted to the residual std over distance (Eq. 10) and D(u, v) by per-pixel least
// squares (Eq. 11); and the board-frame accuracy check (Fig. 5).
#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <iomanip>
#include <numeric>
#include <sstream>

#include <Eigen/Dense>
#include <glog/logging.h>
#include <opencv2/imgproc.hpp>

#include "io/calibration_file.h"
#include "io/depth_rays.h"
#include "io/error.h"
#include "io/parallel.h"
#include "residuals/depth_model.h"
#include "residuals/geometry.h"
#include "residuals/rigid.h"
#include "solver/staged/depth_only_start.h"
#include "solver/staged/staged.h"
#include "solver/staged/staged_depth.h"

namespace rigcal {

namespace {

Eigen::Vector3d Ray(const cv::Mat3d& rays, int u, int v) {
  const cv::Vec3d& r = rays(v, u);
  return Eigen::Vector3d(r[0], r[1], r[2]);
}

// The board's physical outline (margin included) in the ir image, densely sampled; false if any
// sample does not project.
bool BoardOutlineInIr(const Camera& ir, const Eigen::Matrix4d& T_ir_board, const BoardSpec& board,
                      std::vector<Eigen::Vector2d>* poly) {
  const double m = board.margin_mm;
  const double x0 = board.MinX() - m, x1 = board.MaxX() + m, y0 = board.MinY() - m, y1 = board.MaxY() + m;
  const Eigen::Vector3d c[4] = {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}};
  poly->clear();
  for (int e = 0; e < 4; ++e) {
    for (int k = 0; k < 40; ++k) {
      const Eigen::Vector3d p = c[e] + (c[(e + 1) % 4] - c[e]) * (k / 40.0);
      Eigen::Vector2d px;
      if (!ir.Project(ApplyTransform(T_ir_board, p), &px)) return false;
      poly->push_back(px);
    }
  }
  return true;
}

// Polynomial least squares y ~ c0 + c1 x + c2 x^2.
bool FitQuadratic(const std::vector<double>& x, const std::vector<double>& y, double c[3]) {
  if (x.size() < 3) return false;
  Eigen::MatrixXd A(x.size(), 3);
  Eigen::VectorXd b(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    A.row(i) << 1.0, x[i], x[i] * x[i];
    b(i) = y[i];
  }
  // Scale the columns so that mm^2 does not swamp the constant term.
  const Eigen::Vector3d s(1.0, 1e-3, 1e-6);
  const Eigen::Vector3d sol = (A * s.asDiagonal()).colPivHouseholderQr().solve(b);
  for (int i = 0; i < 3; ++i) c[i] = sol(i) * s(i);
  return std::isfinite(c[0]) && std::isfinite(c[1]) && std::isfinite(c[2]);
}

// Eq. 8 on a grid: points from depth (Eq. 5, through the shift and the IR model), a plane fit, and
// the std of Z_D - Z_p with Z_p where the pixel's ray meets the plane. With `depth` given, depth
// values are corrected first.
WallFit FitWall(const cv::Mat1w& raw, const DepthMeasurement& m, const cv::Mat3d& rays, int grid, const DepthCalibration* depth) {
  std::optional<DepthCorrector> corrector;
  if (depth) corrector.emplace(depth->Corrector());
  std::vector<Eigen::Vector3d> pts;
  std::vector<std::pair<int, int>> where;
  for (int v = grid / 2; v < raw.rows; v += grid) {
    for (int u = grid / 2; u < raw.cols; u += grid) {
      if (!m.IsMeasurement(raw(v, u)) || std::isnan(rays(v, u)[0])) continue;
      double z = raw(v, u) * m.unit_mm;
      if (corrector && !corrector->Corrected(depth->D(u, v), z, &z)) continue;
      pts.push_back(z * Ray(rays, u, v));
      where.emplace_back(u, v);
    }
  }
  WallFit w;
  if (!FitPlane(pts, &w.plane, 4.0)) return w;
  double sum = 0, sum2 = 0;
  int n = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const double zp = w.plane.DepthAlongRay(Ray(rays, where[i].first, where[i].second));
    const double dz = pts[i].z() - zp;
    if (std::abs(dz) > 6 * std::max(1.0, w.plane.rms_mm)) continue;  // flying pixels
    sum += dz, sum2 += dz * dz, ++n;
  }
  if (n < 10) return w;
  w.points = n;
  w.std_mm = std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
  w.ok = true;
  return w;
}

// A board frame of the shift search: where the board can be in the depth image, and which of those
// pixels show it.
struct ShiftFrame {
  Eigen::Matrix4d T_ir_board;
  cv::Rect roi;   // where the board can be in the depth image, with room for the search
  cv::Mat1b cls;  // inside roi: 1 board, 2 elsewhere, 0 no depth
};

// The plane of the board in the ir frame, facing the camera (d > 0).
Plane BoardPlaneInIr(const Eigen::Matrix4d& T_ir_board) {
  Plane plane;
  plane.n = T_ir_board.block<3, 1>(0, 2);
  plane.d = plane.n.dot(T_ir_board.block<3, 1>(0, 3));
  if (plane.d < 0) plane.n = -plane.n, plane.d = -plane.d;
  return plane;
}

// A frame whose depth does not show the board where the corners put it (a board moved between the
// colour and the depth capture, something in front of it) would only add a constant to every
// shift's score, or pull it: it disagrees when under half of the board's own outline agrees. Returns
// the share that agrees, or -1 when too little of the outline has depth to tell.
double OutlineAgreement(const ShiftFrame& f, const Camera& ir, const BoardSpec& board) {
  std::vector<Eigen::Vector2d> own;
  BoardSpec tight = board;
  tight.margin_mm = 0;
  if (!BoardOutlineInIr(ir, f.T_ir_board, tight, &own)) return -1;
  std::vector<cv::Point> pts;
  for (const auto& p : own) pts.emplace_back(static_cast<int>(std::lround(p.x() - f.roi.x)), static_cast<int>(std::lround(p.y() - f.roi.y)));
  cv::Mat1b mask(f.roi.size(), uchar(0));
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(1));
  const int seen = cv::countNonZero((f.cls != 0) & (mask == 1)), agree = cv::countNonZero((f.cls == 1) & (mask == 1));
  if (seen <= 50) return -1;
  return static_cast<double>(agree) / seen;
}

// The board frames of the shift search: every board frame with a left pose and its whole (grown)
// outline in the depth image, its pixels classed as board or not against the plane the corners give
// (within max(30 mm, 5%)). Frames whose depth disagrees with their corners are named in `out` and left out.
std::vector<ShiftFrame> ShiftFrames(const CalibrationInput& in, const Camera& ir, const Eigen::Matrix4d& T_ir_left,
                                    const std::map<std::string, Eigen::Matrix4d>& T_left_board, cv::Size size, const StagedOptions& o,
                                    StagedDepth* out, std::vector<std::string>* log) {
  const BoardSpec& board = in.spec.board;
  const double unit = in.spec.depth.unit_mm;
  const cv::Mat3d rays0 = DepthRayMap(ir, size, 0.0, 0.0);
  std::vector<ShiftFrame> frames;
  for (const auto& [stem, raw] : in.board_depth) {
    auto it = T_left_board.find(stem);
    if (it == T_left_board.end() || raw.size() != size) continue;
    ShiftFrame f;
    f.T_ir_board = T_ir_left * it->second;
    BoardSpec big = board;
    big.margin_mm = o.board_margin_mm >= 0 ? o.board_margin_mm : kMaxBoardMarginSquares * board.square_mm;
    std::vector<Eigen::Vector2d> poly;
    if (!BoardOutlineInIr(ir, f.T_ir_board, big, &poly)) continue;
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (const auto& p : poly) x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y()), x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
    const double pad = o.shift_search_px + 4;
    if (x0 - pad < 0 || y0 - 4 < 0 || x1 + pad >= size.width || y1 + 4 >= size.height) continue;  // whole board in view
    f.roi = cv::Rect(cv::Point(static_cast<int>(x0 - pad), static_cast<int>(y0 - 4)),
                     cv::Point(static_cast<int>(x1 + pad) + 1, static_cast<int>(y1 + 4) + 1));
    const Plane plane = BoardPlaneInIr(f.T_ir_board);
    f.cls = cv::Mat1b(f.roi.size(), uchar(0));
    for (int v = 0; v < f.roi.height; ++v) {
      for (int u = 0; u < f.roi.width; ++u) {
        const int U = u + f.roi.x, V = v + f.roi.y;
        if (!in.spec.depth.IsMeasurement(raw(V, U)) || std::isnan(rays0(V, U)[0])) continue;
        const double z = raw(V, U) * unit, zp = plane.DepthAlongRay(Ray(rays0, U, V));
        f.cls(v, u) = std::abs(z - zp) < std::max(30.0, 0.05 * zp) ? 1 : 2;
      }
    }
    const double agree = OutlineAgreement(f, ir, board);
    if (agree >= 0 && agree < 0.5) {
      std::ostringstream m;
      m << "depth of frame " << stem << ": " << std::lround(100.0 * agree)
        << "% of the board's outline where the corners put it has depth within max(30 mm, 5%) of the board plane; "
           "colour and depth disagree; left out of the depth steps";
      log->push_back(m.str());
      out->frames_left_out.push_back(stem);
      continue;
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

// Disagreement between the predicted outline (the board grown by `margin`, moved by -shift) and the
// measured board, summed over frames: board pixels outside it plus other pixels inside it.
double ShiftScore(const std::vector<ShiftFrame>& frames, const Camera& ir, const BoardSpec& board, double shift, double margin) {
  BoardSpec b = board;
  b.margin_mm = margin;
  double total = 0;
  std::vector<Eigen::Vector2d> poly;
  for (const ShiftFrame& f : frames) {
    if (!BoardOutlineInIr(ir, f.T_ir_board, b, &poly)) continue;
    std::vector<cv::Point> pts;
    for (const auto& p : poly)
      pts.emplace_back(static_cast<int>(std::lround((p.x() - shift - f.roi.x) * 256)), static_cast<int>(std::lround((p.y() - f.roi.y) * 256)));
    cv::Mat1b mask(f.roi.size(), uchar(0));
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(1), cv::LINE_8, 8);
    total += cv::countNonZero((f.cls == 1) & (mask == 0)) + cv::countNonZero((f.cls == 2) & (mask == 1));
  }
  return total;
}

// Minimises `score` over lo + k step; returns the middle of the plateau of equally good values (pixels
// without depth count for neither side, so equally good values form a plateau).
double PlateauMiddle(double lo, double hi, double step, const std::function<double(double)>& score, int threads, double* plateau_lo,
                     double* plateau_hi, std::vector<std::string>* log) {
  const int n = static_cast<int>(std::lround((hi - lo) / step)) + 1;
  std::vector<double> sc(n);
  ParallelFor(n, [&](int k) { sc[k] = score(lo + k * step); }, threads);
  const int best = static_cast<int>(std::min_element(sc.begin(), sc.end()) - sc.begin());
  const double limit = sc[best] * 1.002 + 2;
  int a = best, b = best;
  while (a > 0 && sc[a - 1] <= limit) --a;
  while (b + 1 < n && sc[b + 1] <= limit) ++b;
  *plateau_lo = lo + a * step;
  *plateau_hi = lo + b * step;
  if (a == 0 && lo < 0) log->push_back("depth: best alignment at the end of the searched range; widen the search");
  if (b + 1 == n) log->push_back("depth: best alignment at the end of the searched range; widen the search");
  return lo + step * std::round(0.5 * (a + b));
}

}  // namespace

void EstimateDepthShift(const CalibrationInput& in, const Camera& ir, const Eigen::Matrix4d& T_ir_left,
                        const std::map<std::string, Eigen::Matrix4d>& T_left_board, cv::Size size, const StagedOptions& o,
                        StagedDepth* out, std::vector<std::string>* log) {
  const BoardSpec& board = in.spec.board;
  const std::vector<ShiftFrame> frames = ShiftFrames(in, ir, T_ir_left, T_left_board, size, o, out, log);
  out->shift_frames = static_cast<int>(frames.size());
  if (IsDepthOnly(in)) {
    // The ir camera is known from the depth maps alone: its principal point and the shift are one.
    log->push_back("depth shift: depth only (no ir corners), the shift is the ir camera's principal point; held at 0");
    return;
  }
  if (frames.empty()) {
    log->push_back("depth shift: no board frame with a left pose and the whole board in the depth image; shift left at 0");
    return;
  }
  // The board's white margin is not part of the contract's board description, so unless given it is
  // found the same way (a margin grows the outline on all sides, a shift moves it), alternating the
  // two searches.
  const double max_margin = kMaxBoardMarginSquares * board.square_mm;
  double margin = o.board_margin_mm >= 0 ? o.board_margin_mm : 0.5 * board.square_mm;
  double shift = 0.0, mlo, mhi;
  for (int round = 0; round < (o.board_margin_mm >= 0 ? 1 : 3); ++round) {
    if (o.board_margin_mm < 0)
      margin = PlateauMiddle(0.0, max_margin, 0.5, [&](double m) { return ShiftScore(frames, ir, board, shift, m); }, o.threads, &mlo,
                             &mhi, log);
    shift = PlateauMiddle(-o.shift_search_px, o.shift_search_px, o.shift_step_px,
                          [&](double s) { return ShiftScore(frames, ir, board, s, margin); }, o.threads, &out->shift_plateau_lo_px,
                          &out->shift_plateau_hi_px, log);
  }
  out->shift_u_px = shift;
  out->board_margin_mm = margin;
  out->shift_estimated = true;
}

std::vector<WallFit> FitWalls(const CalibrationInput& in, const cv::Mat3d& rays, const StagedOptions& o, StagedDepth* out,
                              std::vector<std::string>* log) {
  std::vector<WallFit> fits;
  for (const auto& [stem, raw] : in.wall_depth) {
    if (raw.size() != rays.size()) {
      log->push_back("wall " + stem + ": depth map size differs from the board depth maps; skipped");
      fits.emplace_back();
      continue;
    }
    WallFit w = FitWall(raw, in.spec.depth, rays, o.wall_grid_px, nullptr);
    fits.push_back(w);
    if (!w.ok) {
      log->push_back("wall " + stem + ": too few depth points for a plane; skipped");
      continue;
    }
    WallDepthStat st;
    st.stem = stem;
    st.distance_mm = w.plane.DepthAlongRay(Eigen::Vector3d::UnitZ());
    st.points = w.points;
    st.std_before_mm = w.std_mm;
    out->walls.push_back(st);
  }
  return fits;
}

namespace {

// Eq. 11's sums of one wall, per pixel: num = Delta Z f(Z), den = f(Z)^2 with Delta Z = Z_p - Z_D.
void WallSums(const cv::Mat1w& raw, const DepthMeasurement& m, const cv::Mat3d& rays, const WallFit& w, const std::vector<double>& W, cv::Mat1d* num,
              cv::Mat1d* den) {
  *num = cv::Mat1d(raw.size(), 0.0);
  *den = cv::Mat1d(raw.size(), 0.0);
  for (int v = 0; v < raw.rows; ++v) {
    for (int u = 0; u < raw.cols; ++u) {
      if (!m.IsMeasurement(raw(v, u)) || std::isnan(rays(v, u)[0])) continue;
      const double z = raw(v, u) * m.unit_mm, zp = w.plane.DepthAlongRay(Ray(rays, u, v));
      const double dz = zp - z;
      if (std::abs(dz) > 6 * std::max(1.0, w.plane.rms_mm)) continue;
      const double f = W[0] + z * (W[1] + z * W[2]);  // Eq. 10
      (*num)(v, u) = dz * f;
      (*den)(v, u) = f * f;
    }
  }
}

// D = num / den where den > 0, else 0; always a new buffer (copies of a DepthCalibration share their
// cv::Mat data). Returns the pixels covered.
int SolveD(const cv::Mat1d& num, const cv::Mat1d& den, cv::Mat1f* D) {
  cv::Mat1f fresh(num.size(), 0.0f);
  int covered = 0;
  for (int v = 0; v < num.rows; ++v)
    for (int u = 0; u < num.cols; ++u)
      if (den(v, u) > 0) fresh(v, u) = static_cast<float>(num(v, u) / den(v, u)), ++covered;
  *D = fresh;
  return covered;
}

}  // namespace

void EstimateDistortion(const CalibrationInput& in, const std::vector<WallFit>& fits, const cv::Mat3d& rays, const StagedOptions& o,
                        DepthCalibration* depth, StagedDepth* out, std::vector<std::string>* log) {
  const cv::Size size = rays.size();
  std::vector<double> dist, stds;
  for (const WallDepthStat& w : out->walls) dist.push_back(w.distance_mm), stds.push_back(w.std_before_mm);
  depth->distortion_map = cv::Mat1f::zeros(size);
  depth->model = "polynomial";
  depth->params.assign(3, 0.0);
  if (dist.size() < 3 || !FitQuadratic(dist, stds, depth->params.data())) {
    depth->params.assign(3, 0.0);
    log->push_back("depth distortion: " + std::to_string(dist.size()) +
                   " usable wall frames, at least 3 are needed for W and D; no correction estimated");
    return;
  }
  // Per-wall sums of Eq. 11, kept apart so that each wall can be left out for a held-out check.
  std::vector<cv::Mat1d> num_i, den_i;
  cv::Mat1d num(size, 0.0), den(size, 0.0);
  size_t k = 0;
  for (const auto& [stem, raw] : in.wall_depth) {
    const WallFit& w = fits[k++];
    if (!w.ok) continue;
    cv::Mat1d ni, di;
    WallSums(raw, in.spec.depth, rays, w, depth->params, &ni, &di);
    num += ni;
    den += di;
    num_i.push_back(ni);
    den_i.push_back(di);
  }
  const int covered = SolveD(num, den, &depth->distortion_map);
  out->d_coverage = static_cast<double>(covered) / size.area();
  // Held out: each wall corrected with the D of the other walls (same W).
  for (size_t j = 0; j < out->walls.size(); ++j) {
    DepthCalibration other = *depth;
    SolveD(num - num_i[j], den - den_i[j], &other.distortion_map);
    size_t m = 0, seen = 0;
    for (const auto& [stem, raw] : in.wall_depth) {
      if (!fits[m++].ok) continue;
      if (seen++ == j) out->walls[j].std_held_out_mm = FitWall(raw, in.spec.depth, rays, o.wall_grid_px, &other).std_mm;
    }
  }
  // rigcal's gauge: D has RMS 1 over the covered pixels and mean >= 0; W carries the magnitude.
  const cv::Mat1b has = den > 0;
  const double rms = std::sqrt(cv::mean(depth->distortion_map.mul(depth->distortion_map), has)[0]);
  if (rms > 0) {
    double scale = 1.0 / rms;
    if (cv::mean(depth->distortion_map, has)[0] < 0) scale = -scale;
    depth->distortion_map *= scale;
    for (double& w : depth->params) w /= scale;
  }
  out->distortion_estimated = true;
  size_t j = 0;
  k = 0;
  for (const auto& [stem, raw] : in.wall_depth) {
    if (!fits[k++].ok) continue;
    out->walls[j++].std_after_mm = FitWall(raw, in.spec.depth, rays, o.wall_grid_px, depth).std_mm;
  }
}

void CheckBoardDepth(const CalibrationInput& in, const Camera& ir, const Eigen::Matrix4d& T_ir_left,
                     const std::map<std::string, Eigen::Matrix4d>& T_left_board, const cv::Mat3d& rays, const DepthCalibration& depth,
                     StagedDepth* out) {
  const cv::Size size = rays.size();
  const BoardSpec& board = in.spec.board;
  const double unit = in.spec.depth.unit_mm;
  std::vector<double> zb, zd;
  double sq_raw = 0, sq_cor = 0;
  const DepthCorrector corrector = depth.Corrector();
  for (const auto& [stem, raw] : in.board_depth) {
    auto it = T_left_board.find(stem);
    if (it == T_left_board.end() || raw.size() != size) continue;
    const Eigen::Matrix4d T_ir_board = T_ir_left * it->second;
    const Plane plane = BoardPlaneInIr(T_ir_board);
    BoardDepthCheck c;
    c.stem = stem;
    c.z_board_mm = plane.d * plane.n.z();  // z of the foot of the perpendicular from the ir origin
    std::vector<Eigen::Vector3d> raw_pts, cor_pts;
    for (int i = 0; i < board.NumCorners(); ++i) {
      Eigen::Vector2d px;
      if (!ir.Project(ApplyTransform(T_ir_board, board.Corner(i)), &px)) continue;
      const int u = static_cast<int>(std::lround(px.x() - depth.shift_u_px));
      const int v = static_cast<int>(std::lround(px.y() - depth.shift_v_px));
      if (u < 0 || v < 0 || u >= size.width || v >= size.height || !in.spec.depth.IsMeasurement(raw(v, u)) || std::isnan(rays(v, u)[0])) continue;
      const double z = raw(v, u) * unit;
      double zc;
      if (!corrector.Corrected(depth.D(u, v), z, &zc)) continue;
      raw_pts.push_back(z * Ray(rays, u, v));
      cor_pts.push_back(zc * Ray(rays, u, v));
    }
    Plane pr, pc;
    if (raw_pts.size() < 10 || !FitPlane(raw_pts, &pr, 3.0) || !FitPlane(cor_pts, &pc, 3.0)) continue;
    c.points = static_cast<int>(raw_pts.size());
    c.z_depth_raw_mm = pr.d * pr.n.z();
    c.z_depth_corrected_mm = pc.d * pc.n.z();
    sq_raw += std::pow(c.z_depth_raw_mm - c.z_board_mm, 2);
    sq_cor += std::pow(c.z_depth_corrected_mm - c.z_board_mm, 2);
    zb.push_back(c.z_board_mm);
    zd.push_back(c.z_depth_corrected_mm);
    out->boards.push_back(c);
  }
  if (!out->boards.empty()) {
    out->board_rms_raw_mm = std::sqrt(sq_raw / out->boards.size());
    out->board_rms_corrected_mm = std::sqrt(sq_cor / out->boards.size());
  }
  if (zb.size() >= 2) {
    const double mx = std::accumulate(zd.begin(), zd.end(), 0.0) / zd.size(), my = std::accumulate(zb.begin(), zb.end(), 0.0) / zb.size();
    double sxy = 0, sxx = 0;
    for (size_t i = 0; i < zb.size(); ++i) sxy += (zd[i] - mx) * (zb[i] - my), sxx += (zd[i] - mx) * (zd[i] - mx);
    if (sxx > 0) {
      out->fit_slope = sxy / sxx;
      out->fit_intercept_mm = my - out->fit_slope * mx;
    }
  }
}

namespace {

// The paper's steps on depth in mm: shift, walls, W and D of the polynomial model, the board check.
StagedDepth EstimatePolynomialMm(const CalibrationInput& in, const RigCalibration& calib,
                                 const std::map<std::string, Eigen::Matrix4d>& T_left_board, const StagedOptions& o,
                                 DepthCalibration* depth, std::vector<std::string>* log) {
  StagedDepth out;
  const Camera& ir = calib.cameras.at("ir");
  depth->measurement = in.spec.depth;
  cv::Size size(ir.width, ir.height);
  if (!in.board_depth.empty()) size = in.board_depth.front().second.size();
  else if (!in.wall_depth.empty()) size = in.wall_depth.front().second.size();
  const Eigen::Matrix4d T_ir_left = InverseTransform(*calib.T_left_ir);
  EstimateDepthShift(in, ir, T_ir_left, T_left_board, size, o, &out, log);
  depth->shift_u_px = out.shift_u_px;
  depth->shift_v_px = 0.0;
  const cv::Mat3d rays = DepthRayMap(ir, size, depth->shift_u_px, depth->shift_v_px);
  const std::vector<WallFit> fits = FitWalls(in, rays, o, &out, log);
  EstimateDistortion(in, fits, rays, o, depth, &out, log);
  CheckBoardDepth(in, ir, T_ir_left, T_left_board, rays, *depth, &out);
  return out;
}

}  // namespace

std::string StagedReport(const StagedResult& r, const CalibrationInput& in) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3);
  s << "# rigcal staged calibration\n\nsource: " << in.source << "\n\n";
  s << "## Table 1 (pixels; Rzeszotarski & Strumillo)\n\n"
    << "| stereo model | Delta_LR | Delta_LI | Delta_LRI | Delta_||y | stereo views | ir views |\n|---|---|---|---|---|---|---|\n";
  for (const auto& row : r.table1) {
    if (!row.ok) {
      s << "| " << row.model << " | failed: " << row.problem << " | | | | | |\n";
      continue;
    }
    s << "| " << row.model << " | " << row.delta_lr << " | " << row.delta_li << " | " << row.delta_lri << " | "
      << row.delta_y << " | " << row.stereo_views << " | " << row.ir_views << " |\n";
  }
  s << "\nDelta_LR, Delta_LI: RMS of OpenCV's stereoCalibrate (left-right, rectified left-ir); Delta_LRI (Eq. 7): mean\n"
       "distance of stereo-triangulated corners reprojected into IR from the IR corners; Delta_||y (Eq. 6): mean\n"
       "|y_L - y_R| after rectification. nan: the step had no data (e.g. no right camera).\n\n";
  s << "## Cameras\n\n";
  for (const auto& [cam, rms] : r.mono_rms_px)
    s << "- " << cam << ": calibrate RMS " << rms << " px over " << r.views.at(cam).size() << " views\n";
  s << "\n```\n" << DescribeCalibration(r.calib) << "```\n";
  if (r.depth) {
    const StagedDepth& d = *r.depth;
    s << "\n## Depth (Section 5)\n\n";
    if (d.shift_estimated)
      s << "shift_u = " << std::setprecision(1) << d.shift_u_px << " px (middle of the equally aligned range " << d.shift_plateau_lo_px
        << " .. " << d.shift_plateau_hi_px << " px, " << d.shift_frames << " board frames, 0.1 px steps; board margin " << d.board_margin_mm << " mm)\n\n" << std::setprecision(3);
    else
      s << "shift not estimated (no usable board frame)\n\n";
    s << "| wall | distance [mm] | points | std before [mm] | std after [mm] | std after, held out [mm] |\n|---|---|---|---|---|---|\n";
    for (const auto& w : d.walls)
      s << "| " << w.stem << " | " << std::setprecision(1) << w.distance_mm << " | " << w.points << " | " << std::setprecision(3)
        << w.std_before_mm << " | " << w.std_after_mm << " | " << w.std_held_out_mm << " |\n";
    s << "\nstd: plane-fit residual std (Eq. 8) on the wall grid. 'after' corrects each wall with the D that\n"
         "its own pixels helped estimate (the paper's figure, optimistic); 'held out' uses the D of the other walls.\n";
    s << "\nD estimated: " << (d.distortion_estimated ? "yes" : "no") << ", coverage " << 100 * d.d_coverage << " % of depth pixels\n\n";
    s << "| board | Z_B [mm] | Z_D raw [mm] | Z'_D corrected [mm] | points |\n|---|---|---|---|---|\n";
    for (const auto& b : d.boards)
      s << "| " << b.stem << " | " << std::setprecision(1) << b.z_board_mm << " | " << b.z_depth_raw_mm << " | "
        << b.z_depth_corrected_mm << " | " << b.points << " |\n";
    s << std::setprecision(3) << "\nRMS(Z_D - Z_B): raw " << d.board_rms_raw_mm << " mm, corrected " << d.board_rms_corrected_mm
      << " mm; linear fit Z_B = " << d.fit_slope << " Z'_D + " << d.fit_intercept_mm << " mm\n";
  }
  if (!r.log.empty()) {
    s << "\n## Notes\n\n";
    for (const auto& l : r.log) s << "- " << l << "\n";
  }
  if (!in.problems.empty()) {
    s << "\n## Frames left out (" << in.problems.size() << ")\n\n";
    for (const auto& p : in.problems) s << "- " << p << "\n";
  }
  return s.str();
}

namespace {

// Raw Kinect disparity to depth in mm (0 = none), for the millimetre steps.
std::vector<std::pair<std::string, cv::Mat1w>> DisparityToMmMaps(const std::vector<std::pair<std::string, cv::Mat1w>>& maps,
                                                                 const DepthMeasurement& m, double c0, double c1) {
  std::vector<std::pair<std::string, cv::Mat1w>> out;
  for (const auto& [stem, raw] : maps) {
    cv::Mat1w mm(raw.size(), uint16_t(0));
    for (int v = 0; v < raw.rows; ++v)
      for (int u = 0; u < raw.cols; ++u) {
        if (!m.IsMeasurement(raw(v, u))) continue;
        const double z = DisparityToMm(m.Value(raw(v, u)), c0, c1);
        if (z >= 1 && z < 65535) mm(v, u) = static_cast<uint16_t>(std::lround(z));
      }
    out.emplace_back(stem, mm);
  }
  return out;
}

}  // namespace

StagedDepth EstimateDepthModel(const CalibrationInput& in, const RigCalibration& calib,
                               const std::map<std::string, Eigen::Matrix4d>& T_left_board, const StagedOptions& o,
                               DepthCalibration* depth, std::vector<std::string>* log) {
  const DepthMeasurement m = in.spec.depth;
  const bool disparity = m.encoding == DepthEncoding::kKinectDisparity;
  const std::string name = !o.depth_model.empty() ? o.depth_model : DefaultDepthModelName(m.encoding);
  const DepthModel* model = FindDepthModel(name);
  if (!model) throw Error("depth model '" + name + "' is not one rigcal knows");
  if (!model->Supports(m.encoding)) throw Error("depth model " + name + " does not work on " + DepthEncodingName(m.encoding) + " depth");
  StagedDepth out;
  double c0 = 0, c1 = 0;
  if (!disparity) {
    out = EstimatePolynomialMm(in, calib, T_left_board, o, depth, log);
  } else {
    // Kinect's c0, c1 along the board rays (the board planes from the left corners), then the
    // millimetre steps on the maps converted with them.
    c0 = 3.1, c1 = -0.0029;
    const double su = calib.depth ? calib.depth->shift_u_px : 0.0, sv = calib.depth ? calib.depth->shift_v_px : 0.0;
    const int n = FitDisparityConstants(in, calib.cameras.at("ir"), *calib.T_left_ir, su, sv, T_left_board, &c0, &c1);
    if (n == 0)
      throw Error("kinect disparity: no board frame with a left pose and disparity on the board, so c0, c1 cannot be fitted");
    std::ostringstream s;
    s << "kinect disparity: c0 " << c0 << ", c1 " << c1 << " from " << n << " board pixels";
    log->push_back(s.str());
    CalibrationInput mm = in;
    mm.spec.depth = DepthMeasurement();
    mm.board_depth = DisparityToMmMaps(in.board_depth, m, c0, c1);
    mm.wall_depth = DisparityToMmMaps(in.wall_depth, m, c0, c1);
    out = EstimatePolynomialMm(mm, calib, T_left_board, o, depth, log);
  }
  // The chosen model's start from the polynomial result (W, D in mm).
  const std::vector<double> W = depth->params;
  depth->measurement = m;
  depth->model = name;
  if (name == "polynomial") {
    if (disparity) depth->params = {W[0], W[1], W[2], c0, c1};
  } else if (name == "herrera") {
    // d_k = d + D exp(a0 - a1 d) with a = 0: the disparity change that moves Z by f(Z_ref) D at 2 m
    // (dZ/dd = -c1 Z^2 / 1000), a start the joint refines with a1.
    const double zr = 2000.0, f = W[0] + zr * (W[1] + zr * W[2]);
    depth->params = {c0, c1, 0.0, 0.0};
    if (!depth->distortion_map.empty()) depth->distortion_map = depth->distortion_map * (-1000.0 * f / (c1 * zr * zr));
    log->push_back("herrera: D started from the polynomial pattern at 2 m, a = (0, 0)");
  } else if (name == "linear") {
    depth->params = disparity ? std::vector<double>{1.0, 0.0, c0, c1} : std::vector<double>{1.0, 0.0};
    depth->distortion_map = cv::Mat1f();
  } else {
    throw Error("depth model " + name + ": the staged steps have no start for it");
  }
  if (const std::string why = depth->Validate(); !why.empty()) throw Error("the staged depth start: " + why);
  return out;
}

}  // namespace rigcal
