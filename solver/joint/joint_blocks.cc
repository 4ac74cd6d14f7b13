#include "solver/joint/joint_blocks.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <opencv2/core.hpp>

#include "io/error.h"
#include "solver/staged/rig_geometry.h"

namespace rigcal {

std::vector<BoardPoses::Entry>::const_iterator BoardPoses::Find(const std::string& stem) const {
  auto it = std::lower_bound(entries_.begin(), entries_.end(), stem, [](const Entry& e, const std::string& s) { return e.first < s; });
  return it != entries_.end() && it->first == stem ? it : entries_.end();
}

const PoseBlocks& BoardPoses::at(const std::string& stem) const {
  auto it = Find(stem);
  if (it == entries_.end()) throw std::out_of_range("no board pose for frame " + stem);
  return it->second;
}

PoseBlocks& BoardPoses::at(const std::string& stem) { return const_cast<PoseBlocks&>(std::as_const(*this).at(stem)); }

size_t BoardPoses::count(const std::string& stem) const { return Find(stem) != entries_.end() ? 1 : 0; }

void BoardPoses::Set(const std::string& stem, const PoseBlocks& pose) {
  auto it = std::lower_bound(entries_.begin(), entries_.end(), stem, [](const Entry& e, const std::string& s) { return e.first < s; });
  if (it != entries_.end() && it->first == stem) it->second = pose;
  else entries_.insert(it, Entry(stem, pose));
}


int DepthMapBlocks::Blocks(int u, int v, double** blocks, double* weights) {
  const int i = std::min(u / cell, nx - 2), j = std::min(v / cell, ny - 2);
  const double a = static_cast<double>(u) / cell - i, c = static_cast<double>(v) / cell - j;
  double* node[4] = {&nodes[j * nx + i], &nodes[j * nx + i + 1], &nodes[(j + 1) * nx + i], &nodes[(j + 1) * nx + i + 1]};
  const double w[4] = {(1 - a) * (1 - c), a * (1 - c), (1 - a) * c, a * c};
  // Only nodes with a weight: a node a pixel does not use must not look like one it does.
  int n = 0;
  for (int k = 0; k < 4; ++k)
    if (w[k] > 0) blocks[n] = node[k], weights[n++] = w[k];
  if (!detail) return n;
  blocks[n] = &fine[static_cast<size_t>(v) * width + u];
  weights[n++] = 1.0;
  return n;
}

void RemoveGridPart(const DepthMapBlocks& map, const std::vector<double>& weight, std::vector<double>* values) {
  DepthMapBlocks& m = const_cast<DepthMapBlocks&>(map);
  const int n = static_cast<int>(m.nodes.size());
  std::vector<Eigen::Triplet<double>> t;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  // Normal equations of the bilinear fit: each pixel touches at most four nodes.
  for (int v = 0; v < m.height; ++v)
    for (int u = 0; u < m.width; ++u) {
      const size_t px = static_cast<size_t>(v) * m.width + u;
      const double wp = weight[px];
      if (!(wp > 0)) continue;
      double* blocks[5];
      double w[5];
      const int k = m.Blocks(u, v, blocks, w) - (m.detail ? 1 : 0);
      for (int a = 0; a < k; ++a) {
        const int ia = static_cast<int>(blocks[a] - m.nodes.data());
        rhs[ia] += wp * w[a] * (*values)[px];
        for (int b = 0; b < k; ++b) t.emplace_back(ia, static_cast<int>(blocks[b] - m.nodes.data()), wp * w[a] * w[b]);
      }
    }
  // A node no pixel reaches gets a tiny ridge (it stays 0).
  double scale = 0;
  for (double wp : weight) scale = std::max(scale, wp);
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, 1e-9 * std::max(scale, 1e-300));
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
  const Eigen::VectorXd c = solver.solve(rhs);
  for (int v = 0; v < m.height; ++v)
    for (int u = 0; u < m.width; ++u) {
      const size_t px = static_cast<size_t>(v) * m.width + u;
      if (!(weight[px] > 0)) {
        (*values)[px] = 0.0;
        continue;
      }
      double* blocks[5];
      double w[5];
      const int k = m.Blocks(u, v, blocks, w) - (m.detail ? 1 : 0);
      double fit = 0;
      for (int a = 0; a < k; ++a) fit += w[a] * c[blocks[a] - m.nodes.data()];
      (*values)[px] -= fit;
    }
}

double DepthMapBlocks::At(int u, int v) const {
  double* b[5];
  double w[5];
  const int n = const_cast<DepthMapBlocks*>(this)->Blocks(u, v, b, w);
  double d = 0;
  for (int k = 0; k < n; ++k) d += w[k] * *b[k];
  return d;
}

Eigen::Vector2d DepthMapBlocks::NodePosition(int index) const {
  const double half_w = 0.5 * (width - 1), half_h = 0.5 * (height - 1);
  const double u = (index % nx) * cell, v = (index / nx) * cell;
  return Eigen::Vector2d((u - half_w) / std::max(half_w, 1.0), (v - half_h) / std::max(half_w, 1.0));
}

int JointBlocks::StemIndex(const std::string& stem) const {
  auto it = std::lower_bound(stems.begin(), stems.end(), stem);
  return it != stems.end() && *it == stem ? static_cast<int>(it - stems.begin()) : -1;
}

namespace {

// Board poses: from the left camera where it saw the board, else through the staged extrinsics.
void StartBoardPoses(const CalibrationInput& in, const StagedResult& start, JointBlocks* b, std::vector<std::string>* log) {
  const RigCalibration& c0 = start.calib;
  std::vector<std::string> all;
  for (const auto& ob : in.corners)
    if (c0.Has(ob.camera)) all.push_back(ob.stem);
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  for (const auto& stem : all) {
    auto it = start.T_left_board.find(stem);
    Eigen::Matrix4d T;
    bool ok = it != start.T_left_board.end();
    if (ok) T = it->second;
    for (const char* cam : {"right", "ir"}) {
      if (ok || !c0.Has(cam)) continue;
      const CornerObservation* ob = in.Find(cam, stem);
      Eigen::Matrix4d T_cam_board;
      if (!ob || !BoardPoseFromCorners(c0.cameras.at(cam), in.spec.board, ob->points, &T_cam_board)) continue;
      T = InverseTransform(c0.CameraFromLeft(cam)) * T_cam_board;
      ok = true;
    }
    if (!ok) {
      log->push_back("board " + stem + ": no pose from any camera's corners; its observations are left out");
      continue;
    }
    b->stems.push_back(stem);
    b->left_board.Set(stem, PoseBlocks::FromMatrix(T));
  }
}

}  // namespace

void SetDepthStart(const CalibrationInput& in, const DepthCalibration& d0, const JointOptions& o, JointBlocks* b) {
  b->has_depth = true;
  b->shift[0] = d0.shift_u_px;
  b->shift[1] = d0.shift_v_px;
  b->depth_model = &d0.Model();
  const DepthEncoding enc = d0.measurement.encoding;
  b->gauge = b->depth_model->MakeGauge(d0.params, enc);
  b->depth_params.assign(b->depth_model->NumSolveParams(enc), 0.0);
  double k = 0;
  b->depth_model->ToSolve(b->gauge, d0.params, b->depth_params.data(), &k);
  cv::Size size = in.image_sizes.count("ir") ? in.image_sizes.at("ir") : cv::Size();
  if (!in.board_depth.empty()) size = in.board_depth.front().second.size();
  else if (!in.wall_depth.empty()) size = in.wall_depth.front().second.size();
  DepthMapBlocks& m = b->dmap;
  m.width = size.width;
  m.height = size.height;
  m.cell = o.d_cell_px == 1 ? 16 : o.d_cell_px;
  m.detail = o.d_cell_px == 1;
  m.nx = (size.width - 1) / m.cell + 2;
  m.ny = (size.height - 1) / m.cell + 2;
  m.nodes.assign(static_cast<size_t>(m.nx) * m.ny, 0.0);
  if (m.detail) m.fine.assign(static_cast<size_t>(size.area()), 0.0);
  if (!b->depth_model->HasPattern() || k == 0.0) return;
  for (int j = 0; j < m.ny; ++j)
    for (int i = 0; i < m.nx; ++i)
      m.nodes[j * m.nx + i] = k * d0.D(std::min(i * m.cell, size.width - 1), std::min(j * m.cell, size.height - 1));
  // The detail starts at 0: its first update, before the first solve, estimates it from the data
  // with its shrinkage (solver/joint/joint_detail.h). The staged start's per-pixel D from 3 walls is mostly
  // noise, and taken whole it led the first solve astray (ir fx 17 px off).
}

JointBlocks BlocksFromStart(const CalibrationInput& in, const StagedResult& start, const JointOptions& o,
                            std::vector<std::string>* log) {
  JointBlocks b;
  const RigCalibration& c0 = start.calib;
  for (const auto& [name, cam] : c0.cameras) b.intr[name] = cam.params, b.models[name] = cam.model;
  if (c0.Has("right")) b.right_left = PoseBlocks::FromMatrix(InverseTransform(*c0.T_left_right));
  if (c0.Has("ir")) b.ir_left = PoseBlocks::FromMatrix(InverseTransform(*c0.T_left_ir));
  StartBoardPoses(in, start, &b, log);
  if (c0.depth && c0.Has("ir")) SetDepthStart(in, *c0.depth, o, &b);
  return b;
}

void CopyBlockValues(const JointBlocks& from, JointBlocks* to) {
  CopyCameraValues(from, to);
  for (auto& [stem, m] : to->wall_m) m = from.wall_m.at(stem);
  to->shift[0] = from.shift[0], to->shift[1] = from.shift[1];
  std::copy(from.depth_params.begin(), from.depth_params.end(), to->depth_params.begin());
  std::copy(from.dmap.nodes.begin(), from.dmap.nodes.end(), to->dmap.nodes.begin());
  std::copy(from.dmap.fine.begin(), from.dmap.fine.end(), to->dmap.fine.begin());
}

void CopyCameraValues(const JointBlocks& from, JointBlocks* to) {
  for (auto& [cam, v] : to->intr) std::copy(from.intr.at(cam).begin(), from.intr.at(cam).end(), v.begin());
  to->right_left = from.right_left;
  to->ir_left = from.ir_left;
  for (auto& [stem, pose] : to->left_board) pose = from.left_board.at(stem);
}

RigCalibration CalibrationFromBlocks(const JointBlocks& b, const RigCalibration& start, const cv::Mat1b& estimated) {
  RigCalibration c = start;
  for (auto& [name, cam] : c.cameras) cam.params = b.intr.at(name);
  if (c.Has("right")) c.T_left_right = InverseTransform(b.right_left.ToMatrix());
  if (c.Has("ir")) c.T_left_ir = InverseTransform(b.ir_left.ToMatrix());
  if (!b.has_depth) return c;
  DepthCalibration& d = *c.depth;
  d.shift_u_px = b.shift[0];
  d.shift_v_px = b.shift[1];
  const DepthModel& model = *b.depth_model;
  if (!model.HasPattern()) {
    d.params = model.FromSolve(b.gauge, b.depth_params.data(), 1.0);
    d.distortion_map.release();
    return c;
  }
  const DepthMapBlocks& m = b.dmap;
  cv::Mat1f D(m.height, m.width, 0.0f);
  for (int v = 0; v < m.height; ++v)
    for (int u = 0; u < m.width; ++u) D(v, u) = static_cast<float>(m.At(u, v));
  // D_file = D_solve / k with RMS 1 over the estimated pixels (mean >= 0 where the sign is free).
  const bool any = !estimated.empty() && cv::countNonZero(estimated) > 0;
  const double rms = std::sqrt(cv::mean(D.mul(D), any ? estimated : cv::noArray())[0]);
  double k = rms > 0 ? rms : 1.0;
  if (model.AllowsNegativeScale() && cv::mean(D, any ? estimated : cv::noArray())[0] < 0) k = -k;
  // Scaled in this function's own buffer: `d` is a copy of the start, whose map shares its pixels
  // with the start's; assigning D * (1 / k) to it would write into them (cv::Mat::create keeps a
  // buffer of the right size), changing the caller's start in place.
  D *= 1.0 / k;
  d.distortion_map = D;
  d.params = model.FromSolve(b.gauge, b.depth_params.data(), k);
  return c;
}

}  // namespace rigcal
