#include "solver/joint/depth_samples.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <tuple>

#include "io/depth_rays.h"
#include "residuals/geometry.h"
#include "residuals/rigid.h"

namespace rigcal {

namespace {

void BoardSamples(const CalibrationInput& in, const StagedResult& start, const JointOptions& o, const JointBlocks& b,
                  const cv::Mat3d& rays, std::vector<DepthSample>* out) {
  const BoardSpec& board = in.spec.board;
  const DepthMeasurement& meas = in.spec.depth;
  const Camera& ir = start.calib.cameras.at("ir");
  const double margin = start.depth && std::isfinite(start.depth->board_margin_mm) ? start.depth->board_margin_mm : 0.0;
  const Eigen::Matrix4d T_ir_left = b.ir_left.ToMatrix();
  for (const auto& [stem, raw] : in.board_depth) {
    const int frame = b.StemIndex(stem);
    if (frame < 0 || raw.size() != rays.size()) continue;
    const Eigen::Matrix4d T_board_ir = InverseTransform(T_ir_left * b.left_board.at(stem).ToMatrix());
    const Eigen::Matrix3d R = T_board_ir.topLeftCorner<3, 3>();
    const Eigen::Vector3d org = T_board_ir.topRightCorner<3, 1>();
    const double z_mid = InverseTransform(T_board_ir)(2, 3);
    const double inset_mm = o.board_edge_inset_px * z_mid / ir.fx();
    for (int v = 0; v < raw.rows; v += o.depth_step_px) {
      for (int u = 0; u < raw.cols; u += o.depth_step_px) {
        const cv::Vec3d& ray = rays(v, u);
        if (!meas.IsMeasurement(raw(v, u)) || std::isnan(ray[0])) continue;
        const Eigen::Vector3d d = R * Eigen::Vector3d(ray[0], ray[1], 1.0);
        const double t = -org.z() / d.z();
        const double x = org.x() + t * d.x(), y = org.y() + t * d.y();
        if (!(t > 0) || x < board.MinX() - margin + inset_mm || x > board.MaxX() + margin - inset_mm ||
            y < board.MinY() - margin + inset_mm || y > board.MaxY() + margin - inset_mm)
          continue;
        out->push_back({u, v, meas.Value(raw(v, u)), frame, false});
      }
    }
  }
}

void WallSamples(const CalibrationInput& in, const StagedResult& start, const JointOptions& o, JointBlocks* b,
                 const cv::Mat3d& rays, std::vector<DepthSample>* out, std::vector<std::string>* log) {
  const DepthMeasurement& meas = in.spec.depth;
  const DepthCalibration& d0 = *start.calib.depth;
  const DepthCorrector corrector = d0.Corrector();
  for (const auto& [stem, raw] : in.wall_depth) {
    if (raw.size() != rays.size()) {
      log->push_back("wall " + stem + ": its size differs from the board depth maps; left out");
      continue;
    }
    // Initial plane: a fit to the points corrected by the start's depth model.
    std::vector<Eigen::Vector3d> pts;
    for (int v = 2; v < raw.rows; v += 5)
      for (int u = 2; u < raw.cols; u += 5) {
        const cv::Vec3d& ray = rays(v, u);
        double z;
        if (!meas.IsMeasurement(raw(v, u)) || std::isnan(ray[0]) || !corrector.Corrected(d0.D(u, v), meas.Value(raw(v, u)), &z))
          continue;
        pts.push_back(z * Eigen::Vector3d(ray[0], ray[1], 1.0));
      }
    Plane plane;
    if (!FitPlane(pts, &plane, 4.0) || !(plane.d > 0)) {
      log->push_back("wall " + stem + ": no initial plane; left out");
      continue;
    }
    const int wi = static_cast<int>(b->wall_stems.size());
    b->wall_stems.push_back(stem);
    b->wall_m[stem] = plane.n / plane.d;
    for (int v = 0; v < raw.rows; v += o.depth_step_px)
      for (int u = 0; u < raw.cols; u += o.depth_step_px)
        if (meas.IsMeasurement(raw(v, u)) && !std::isnan(rays(v, u)[0])) out->push_back({u, v, meas.Value(raw(v, u)), wi, true});
  }
}

}  // namespace

std::vector<DepthSample> ChooseDepthSamples(const CalibrationInput& in, const StagedResult& start, const JointOptions& o,
                                            JointBlocks* b, std::vector<std::string>* log) {
  std::vector<DepthSample> out;
  if (!b->has_depth) return out;
  const Camera& ir = start.calib.cameras.at("ir");
  // The starting rays of every depth pixel, once for all frames (selection and wall starts only;
  // the solve's rays and Jacobians live in the DepthGeometryCache).
  const cv::Mat3d rays = DepthRayMap(ir, cv::Size(b->dmap.width, b->dmap.height), b->shift[0], b->shift[1], o.threads);
  BoardSamples(in, start, o, *b, rays, &out);
  WallSamples(in, start, o, b, rays, &out, log);
  return out;
}

bool ChooseBoardSamplesAgain(const CalibrationInput& in, const StagedResult& current, const JointOptions& o,
                             const JointBlocks& b, double max_changed, std::vector<DepthSample>* previous, int* changed) {
  if (!b.has_depth) return false;
  const cv::Mat3d rays = DepthRayMap(current.calib.cameras.at("ir"), cv::Size(b.dmap.width, b.dmap.height), b.shift[0], b.shift[1], o.threads);
  std::vector<DepthSample> board;
  BoardSamples(in, current, o, b, rays, &board);
  // The two selections compared as sets of (frame, row, column).
  auto key = [](const DepthSample& s) { return std::make_tuple(s.frame, s.v, s.u); };
  std::vector<std::tuple<int, int, int>> before, after;
  for (const DepthSample& s : *previous)
    if (!s.wall) before.push_back(key(s));
  for (const DepthSample& s : board) after.push_back(key(s));
  std::sort(before.begin(), before.end());
  std::sort(after.begin(), after.end());
  std::vector<std::tuple<int, int, int>> both;
  std::set_intersection(before.begin(), before.end(), after.begin(), after.end(), std::back_inserter(both));
  *changed = static_cast<int>(before.size() + after.size() - 2 * both.size());
  if (*changed <= max_changed * std::max<size_t>(before.size(), 1)) return false;
  for (const DepthSample& s : *previous)
    if (s.wall) board.push_back(s);
  *previous = std::move(board);
  return true;
}

}  // namespace rigcal
