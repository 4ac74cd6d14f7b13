#include "io/simulate.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <set>
#include <random>
#include <sstream>

#include <glog/logging.h>
#include <opencv2/imgproc.hpp>

#include "io/atomic_file.h"
#include "io/calibration_file.h"
#include "io/depth_rays.h"
#include "io/rectification.h"
#include "io/error.h"
#include "io/parallel.h"
#include "io/yaml_util.h"
#include "residuals/depth_model.h"
#include "residuals/rigid.h"

namespace fs = std::filesystem;

namespace rigcal {

namespace {

// Independent, reproducible seeds for each (purpose, frame, sensor), so that parallel work gives
// the same data in any order.
uint64_t Mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
uint64_t SubSeed(uint64_t seed, uint64_t a, uint64_t b = 0, uint64_t c = 0) {
  return Mix(Mix(Mix(seed ^ 0x5eed) ^ a) ^ (b * 0x100000001b3ull)) ^ Mix(c + 17);
}

std::string Stem(const std::string& prefix, int i, int total) {
  std::ostringstream s;
  s << prefix << std::setw(std::max<int>(3, static_cast<int>(std::to_string(std::max(total - 1, 0)).size())))
    << std::setfill('0') << i;
  return s.str();
}


// Is the whole printed board (outer squares plus a quiet zone of half the margin) inside the image,
// with the board's front facing the camera?
bool FullyVisible(const Camera& cam, const Eigen::Matrix4d& T_cam_board, const BoardSpec& board, double margin_px = 3.0) {
  const Eigen::Matrix4d T_board_cam = InverseTransform(T_cam_board);
  if (!(T_board_cam(2, 3) < 0)) return false;  // board z points away from the camera in front of it
  const double q = 0.5 * std::min(board.margin_mm, board.square_mm);
  const double x0 = board.MinX() - q, x1 = board.MaxX() + q, y0 = board.MinY() - q, y1 = board.MaxY() + q;
  const int n = 24;
  for (int i = 0; i <= n; ++i) {
    const double a = static_cast<double>(i) / n;
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(x0 + a * (x1 - x0), y0, 0), Eigen::Vector3d(x0 + a * (x1 - x0), y1, 0),
                                     Eigen::Vector3d(x0, y0 + a * (y1 - y0), 0), Eigen::Vector3d(x1, y0 + a * (y1 - y0), 0)}) {
      Eigen::Vector2d px;
      if (!cam.Project(ApplyTransform(T_cam_board, p), &px) || !cam.InImage(px, margin_px)) return false;
    }
  }
  return true;
}

// Rotation taking z to `z_axis` with x as close as possible to `x_hint`.
Eigen::Matrix3d FrameFromAxes(const Eigen::Vector3d& z_axis, const Eigen::Vector3d& x_hint) {
  const Eigen::Vector3d z = z_axis.normalized();
  Eigen::Vector3d x = x_hint - x_hint.dot(z) * z;
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitY().cross(z);
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

Eigen::Vector3d RandomPerpendicular(const Eigen::Vector3d& axis, std::mt19937_64& gen) {
  std::uniform_real_distribution<double> angle(0, 2 * M_PI);
  const Eigen::Matrix3d F = FrameFromAxes(axis, Eigen::Vector3d::UnitX());
  const double a = angle(gen);
  return F.col(0) * std::cos(a) + F.col(1) * std::sin(a);
}

// A board pose whose centre is at `centre` (left frame), facing `eye` with the given tilt and roll.
Eigen::Matrix4d BoardPoseAt(const BoardSpec& board, const Eigen::Vector3d& centre, const Eigen::Vector3d& eye,
                            double tilt_rad, double roll_rad, std::mt19937_64& gen) {
  const Eigen::Vector3d view = (centre - eye).normalized();
  const Eigen::Vector3d axis = RandomPerpendicular(view, gen);
  const Eigen::Vector3d z = Eigen::AngleAxisd(tilt_rad, axis) * view;
  Eigen::Matrix3d R = FrameFromAxes(z, Eigen::Vector3d::UnitX());
  R = Eigen::AngleAxisd(roll_rad, z).toRotationMatrix() * R;
  const Eigen::Vector3d board_centre(0.5 * (board.cols - 1) * board.square_mm, 0.5 * (board.rows - 1) * board.square_mm, 0);
  return MakeTransform(R, centre - R * board_centre);
}

std::vector<Eigen::Matrix4d> RandomBoardPoses(const Scenario& sc, std::mt19937_64& gen) {
  const BoardFrameSettings& bf = sc.board_frames;
  const Camera& left = sc.rig.cameras.at("left");
  const Camera* ir = sc.rig.Has("ir") ? &sc.rig.cameras.at("ir") : nullptr;
  const Eigen::Matrix4d T_ir_left = ir ? sc.rig.CameraFromLeft("ir") : Eigen::Matrix4d::Identity();
  std::uniform_real_distribution<double> uni(0, 1);
  const int gx = 5, gy = 4;  // left image cells visited in turn, corners included
  std::vector<Eigen::Matrix4d> poses;
  int cell = 0;
  for (int k = 0; k < bf.count; ++k) {
    const bool want_ir = ir && std::floor((k + 1) * bf.ir_fraction) > std::floor(k * bf.ir_fraction);
    bool placed = false;
    for (int attempt = 0; attempt < 2000 && !placed; ++attempt) {
      const double dist = bf.min_mm + uni(gen) * (bf.max_mm - bf.min_mm);
      Eigen::Vector3d eye = Eigen::Vector3d::Zero(), dir;
      Eigen::Vector3d ray;
      if (want_ir) {
        const Eigen::Vector2d px((0.2 + 0.6 * uni(gen)) * ir->width, (0.2 + 0.6 * uni(gen)) * ir->height);
        if (!ir->Unproject(px, &ray)) continue;
        const Eigen::Matrix4d T_left_ir = *sc.rig.T_left_ir;
        dir = T_left_ir.topLeftCorner<3, 3>() * ray.normalized();
        eye = T_left_ir.topRightCorner<3, 1>();
      } else {
        // Later attempts widen the cell towards the image centre: a corner cell may not fit a board.
        const double shrink = std::min(1.0, attempt / 1500.0);
        const int c = cell % (gx * gy);
        double fu = (c % gx + uni(gen)) / gx, fv = (c / gx + uni(gen)) / gy;
        fu = 0.5 + (fu - 0.5) * (1 - 0.5 * shrink);
        fv = 0.5 + (fv - 0.5) * (1 - 0.5 * shrink);
        if (!left.Unproject(Eigen::Vector2d(fu * left.width, fv * left.height), &ray)) continue;
        dir = ray.normalized();
      }
      const double tilt = uni(gen) * bf.max_tilt_deg * M_PI / 180;
      const double roll = (2 * uni(gen) - 1) * bf.max_roll_deg * M_PI / 180;
      const Eigen::Matrix4d T = BoardPoseAt(sc.board, eye + dist * dir, eye, tilt, roll, gen);
      if (!FullyVisible(left, T, sc.board)) continue;
      if (want_ir && !FullyVisible(*ir, T_ir_left * T, sc.board)) continue;
      poses.push_back(T);
      placed = true;
    }
    if (!placed)
      throw Error(sc.path, "no board pose of frame " + std::to_string(k) +
                               " fits the view; check board size, distance_mm and the cameras");
    if (!want_ir) ++cell;
  }
  return poses;
}

// The second paper's layout: planes on a hemisphere facing its centre, seen from rig viewpoints near
// the centre. Returns poses and stems "v<j>p<i>" of every (viewpoint, plane) the left camera sees whole.
void HemispherePoses(const Scenario& sc, std::mt19937_64& gen, std::vector<Eigen::Matrix4d>* poses,
                     std::vector<std::string>* stems) {
  const BoardFrameSettings& bf = sc.board_frames;
  std::uniform_real_distribution<double> uni(-1, 1);
  const double golden = M_PI * (3 - std::sqrt(5.0));
  const double spread = bf.spread_deg * M_PI / 180;
  std::vector<Eigen::Matrix4d> T_world_plane;
  for (int i = 0; i < bf.planes; ++i) {
    const double alpha = spread * std::sqrt((i + 0.5) / bf.planes), az = i * golden;
    const Eigen::Vector3d dir(std::sin(alpha) * std::cos(az), std::sin(alpha) * std::sin(az), std::cos(alpha));
    T_world_plane.push_back(BoardPoseAt(sc.board, bf.radius_mm * dir, Eigen::Vector3d::Zero(), 0.0,
                                        uni(gen) * bf.max_roll_deg * M_PI / 180, gen));
  }
  for (int j = 0; j < bf.viewpoints; ++j) {
    const double alpha = 0.6 * spread * std::sqrt((j + 0.5) / bf.viewpoints), az = j * golden + 1.0;
    const Eigen::Vector3d look(std::sin(alpha) * std::cos(az), std::sin(alpha) * std::sin(az), std::cos(alpha));
    const Eigen::Vector3d pos(300 * uni(gen), 300 * uni(gen), 300 * uni(gen));
    Eigen::Matrix3d R = FrameFromAxes(look, Eigen::Vector3d::UnitX());
    R = Eigen::AngleAxisd(uni(gen) * 10 * M_PI / 180, look).toRotationMatrix() * R;
    const Eigen::Matrix4d T_left_world = InverseTransform(MakeTransform(R, pos));
    for (int i = 0; i < bf.planes; ++i) {
      const Eigen::Matrix4d T = T_left_world * T_world_plane[i];
      if (!FullyVisible(sc.rig.cameras.at("left"), T, sc.board)) continue;
      poses->push_back(T);
      stems->push_back("v" + std::to_string(j) + "p" + (i < 10 ? "0" : "") + std::to_string(i));
    }
  }
  if (poses->empty()) throw Error(sc.path, "no plane of the hemisphere is seen whole from any viewpoint");
}

std::vector<Eigen::Vector4d> WallPlanes(const Scenario& sc, std::mt19937_64& gen) {
  std::uniform_real_distribution<double> uni(0, 1);
  std::vector<Eigen::Vector4d> planes;
  const WallFrameSettings& w = sc.wall_frames;
  for (int i = 0; i < w.count; ++i) {
    // Distances spread evenly over the range (the paper's sequence), jittered within their slot.
    const double d = w.min_mm + (w.max_mm - w.min_mm) * (i + uni(gen)) / w.count;
    const Eigen::Vector3d axis = RandomPerpendicular(Eigen::Vector3d::UnitZ(), gen);
    const Eigen::Vector3d n = Eigen::AngleAxisd(uni(gen) * w.max_tilt_deg * M_PI / 180, axis) * Eigen::Vector3d::UnitZ();
    planes.emplace_back(n.x(), n.y(), n.z(), d * n.z());  // the wall meets the ir axis at Z = d
  }
  return planes;
}

// Rays of the corners of every pixel ((W+1) x (H+1), at u - 0.5, v - 0.5), NaN where the model has no ray.
// Rays (z = 1, ir frame) of every depth pixel through the shift and the ir model.
cv::Mat3d DepthPixelRays(const RigCalibration& rig) {
  const Camera& ir = rig.cameras.at("ir");
  return DepthRayMap(ir, cv::Size(ir.width, ir.height), rig.depth->shift_u_px, rig.depth->shift_v_px);
}

constexpr double kNoPanel[4] = {0, 0, 0, 0};

cv::Mat RenderWithRays(const cv::Mat3d& corner_rays, const Eigen::Matrix4d& T_cam_board, const BoardSpec& board,
                       const ImageSettings& is, uint64_t noise_seed, const double* panel_mm) {
  const int H = corner_rays.rows - 1, W = corner_rays.cols - 1;
  const Eigen::Matrix4d T_board_cam = InverseTransform(T_cam_board);
  const Eigen::Matrix3d R = T_board_cam.topLeftCorner<3, 3>();
  const Eigen::Vector3d o = T_board_cam.topRightCorner<3, 1>();
  // Board-plane coordinates of every pixel corner; state 0 = on plane, 1 = misses plane, 2 = no ray.
  cv::Mat2d bp(H + 1, W + 1);
  cv::Mat1b state(H + 1, W + 1);
  for (int v = 0; v <= H; ++v) {
    for (int u = 0; u <= W; ++u) {
      const cv::Vec3d& r = corner_rays(v, u);
      if (std::isnan(r[0])) {
        state(v, u) = 2;
        continue;
      }
      const Eigen::Vector3d d = R * Eigen::Vector3d(r[0], r[1], r[2]);
      const double t = -o.z() / d.z();
      if (!(t > 0) || !std::isfinite(t)) {
        state(v, u) = 1;
        continue;
      }
      state(v, u) = 0;
      bp(v, u) = cv::Vec2d(o.x() + t * d.x(), o.y() + t * d.y());
    }
  }
  const double s = board.square_mm, m = board.margin_mm;
  const double* pn = panel_mm;
  auto intensity = [&](double x, double y) {
    if (x >= board.MinX() && x < board.MaxX() && y >= board.MinY() && y < board.MaxY()) {
      const int a = static_cast<int>(std::floor(x / s)), b = static_cast<int>(std::floor(y / s));
      return BoardSpec::SquareIsBlack(a, b) != is.inverted ? is.black : is.white;
    }
    if (x >= board.MinX() - m && x <= board.MaxX() + m && y >= board.MinY() - m && y <= board.MaxY() + m) return is.white;
    if (x >= board.MinX() - m - pn[0] && x <= board.MaxX() + m + pn[1] && y >= board.MinY() - m - pn[2] && y <= board.MaxY() + m + pn[3])
      return is.panel;
    return is.background;
  };
  cv::Mat1f img(H, W);
  const int ss = is.supersample;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const uchar s00 = state(v, u), s10 = state(v, u + 1), s01 = state(v + 1, u), s11 = state(v + 1, u + 1);
      if (s00 == 2 || s10 == 2 || s01 == 2 || s11 == 2) {
        img(v, u) = 0.0f;  // beyond the lens' field of view: dark
        continue;
      }
      if (s00 || s10 || s01 || s11) {
        img(v, u) = static_cast<float>(is.background);
        continue;
      }
      const cv::Vec2d p00 = bp(v, u), p10 = bp(v, u + 1), p01 = bp(v + 1, u), p11 = bp(v + 1, u + 1);
      const double i00 = intensity(p00[0], p00[1]);
      const double extent = std::max({std::abs(p10[0] - p00[0]) + std::abs(p10[1] - p00[1]),
                                      std::abs(p01[0] - p00[0]) + std::abs(p01[1] - p00[1]),
                                      std::abs(p11[0] - p00[0]) + std::abs(p11[1] - p00[1])});
      if (extent < 0.5 * s && i00 == intensity(p10[0], p10[1]) && i00 == intensity(p01[0], p01[1]) &&
          i00 == intensity(p11[0], p11[1])) {
        img(v, u) = static_cast<float>(i00);
        continue;
      }
      // Box filter over the pixel: the footprint on the board is bilinear in the pixel corners
      // (exact rays at the corners; the map is affine to far below a pixel's size within it).
      double sum = 0;
      for (int j = 0; j < ss; ++j) {
        const double b = (j + 0.5) / ss;
        for (int i = 0; i < ss; ++i) {
          const double a = (i + 0.5) / ss;
          const double x = (1 - a) * (1 - b) * p00[0] + a * (1 - b) * p10[0] + (1 - a) * b * p01[0] + a * b * p11[0];
          const double y = (1 - a) * (1 - b) * p00[1] + a * (1 - b) * p10[1] + (1 - a) * b * p01[1] + a * b * p11[1];
          sum += intensity(x, y);
        }
      }
      img(v, u) = static_cast<float>(sum / (ss * ss));
    }
  }
  return FinishImage(img, is, noise_seed);
}

// An 8-bit IR rendering as a 16-bit IR stream writes it (ImageSettings::ir_bits): offset + scale g, a
// share of the pixels saturated.
cv::Mat SixteenBitIr(const cv::Mat& grey, const ImageSettings& is, uint64_t seed) {
  cv::Mat1w out;
  grey.convertTo(out, CV_16U, is.ir_scale, is.ir_offset);
  std::mt19937_64 gen(seed);
  std::uniform_int_distribution<int> ru(0, out.cols - 1), rv(0, out.rows - 1);
  const long n = std::lround(is.ir_speckles * out.total());
  for (long k = 0; k < n; ++k) out(rv(gen), ru(gen)) = 65535;
  return out;
}

// Z (in the frame of `rays`, which have z = 1) of the surface each ray meets, for a camera at T_ir_cam:
// board frames (T_ir_board) hit the board's physical extent, else the fronto-parallel background
// z_ir = background_mm; wall frames hit the wall plane (ir frame). `range` applies the depth sensor's
// measurement range to z in the ir frame.
cv::Mat1d TrueDepthWithRays(const cv::Mat3d& rays, const Eigen::Matrix4d& T_ir_cam, const DepthSimulation& sim,
                            const BoardSpec& board, const Eigen::Matrix4d* T_ir_board, const Eigen::Vector4d* wall,
                            bool range, cv::Mat1b* surface_id) {
  cv::Mat1d z(rays.size(), 0.0);
  cv::Mat1b id(rays.size(), uchar(0));
  const Eigen::Matrix3d R_ir_cam = T_ir_cam.topLeftCorner<3, 3>();
  const Eigen::Vector3d o_ir = T_ir_cam.topRightCorner<3, 1>();
  Eigen::Matrix3d R = R_ir_cam;  // ray directions into the board frame (board frames)
  Eigen::Vector3d o = o_ir;
  if (T_ir_board) {
    const Eigen::Matrix4d T_board_cam = InverseTransform(*T_ir_board) * T_ir_cam;
    R = T_board_cam.topLeftCorner<3, 3>();
    o = T_board_cam.topRightCorner<3, 1>();
  }
  const double m = board.margin_mm;
  const double* pn = sim.panel_mm;  // the panel the board is printed on: the depth sees it all
  for (int v = 0; v < rays.rows; ++v) {
    for (int u = 0; u < rays.cols; ++u) {
      const cv::Vec3d& rv = rays(v, u);
      if (std::isnan(rv[0])) continue;
      const Eigen::Vector3d r(rv[0], rv[1], rv[2]);
      double t = NAN;
      uchar which = 2;
      if (wall) {
        t = ((*wall)(3) - wall->head<3>().dot(o_ir)) / wall->head<3>().dot(R_ir_cam * r);
      } else {
        const Eigen::Vector3d d = R * r;
        const double tb = -o.z() / d.z();
        const double x = o.x() + tb * d.x(), y = o.y() + tb * d.y();
        if (tb > 0 && x >= board.MinX() - m - pn[0] && x <= board.MaxX() + m + pn[1] && y >= board.MinY() - m - pn[2] &&
            y <= board.MaxY() + m + pn[3]) {
          t = tb;
          which = 1;
        } else {
          t = (sim.background_mm - o_ir.z()) / (R_ir_cam * r).z();
        }
      }
      if (!(t > 0)) continue;
      // The ray has z = 1, so the ray parameter is Z in the camera's frame.
      if (range) {
        const double z_ir = o_ir.z() + t * (R_ir_cam * r).z();
        if (!(z_ir >= sim.min_mm && z_ir <= sim.max_mm)) continue;
      }
      z(v, u) = t;
      id(v, u) = which;
    }
  }
  if (surface_id) *surface_id = id;
  return z;
}

ViewDepthTruth ViewTruthWithRays(const RigCalibration& rig, const DepthSimulation& sim, const BoardSpec& board,
                                 const cv::Mat3d& rays, const Eigen::Matrix4d& T_ir_view, const Eigen::Matrix4d* T_ir_board,
                                 const Eigen::Vector4d* wall, const cv::Mat3d& depth_rays, const cv::Mat1d& depth_truth) {
  ViewDepthTruth out;
  cv::Mat1d z = TrueDepthWithRays(rays, T_ir_view, sim, board, T_ir_board, wall, false, &out.surface_id);
  z.convertTo(out.depth_mm, CV_32F);
  out.seen_by_depth = SeenByDepth(rig, rays, T_ir_view, out.depth_mm, depth_rays, depth_truth);
  return out;
}

}  // namespace

cv::Mat3d PixelCornerRays(const Camera& cam) {
  cv::Mat3d rays(cam.height + 1, cam.width + 1);
  ParallelFor(cam.height + 1, [&](int v) {
    for (int u = 0; u <= cam.width; ++u) {
      Eigen::Vector3d r;
      if (cam.Unproject(Eigen::Vector2d(u - 0.5, v - 0.5), &r)) rays(v, u) = cv::Vec3d(r.x(), r.y(), r.z());
      else rays(v, u) = cv::Vec3d(NAN, NAN, NAN);
    }
  });
  return rays;
}

TruthViews MakeTruthViews(const Scenario& sc, const SimulateOptions& options, SimulatedDataset* sim) {
  TruthViews views;
  if (!options.view_truth || !sc.rig.depth || !sc.rig.Has("left")) return views;
  const Eigen::Matrix4d T_ir_left = sc.rig.CameraFromLeft("ir");
  views["left"] = {CameraRayMap(sc.rig.cameras.at("left"), options.threads), T_ir_left};
  if (sc.rig.Has("right")) {
    if (!sim->truth_rectification) sim->truth_rectification = ComputeRectification(sc.rig);
    const Rectification& rect = *sim->truth_rectification;
    const Camera rectified = Camera::Make(CameraModelType::kPinhole, rect.size.width, rect.size.height, rect.P1.at<double>(0, 0),
                                          rect.P1.at<double>(1, 1), rect.P1.at<double>(0, 2), rect.P1.at<double>(1, 2), {});
    views["rectified_left"] = {CameraRayMap(rectified, options.threads), T_ir_left * InverseTransform(rect.RectFromLeft())};
  }
  return views;
}

cv::Mat1b SeenByDepth(const RigCalibration& rig, const cv::Mat3d& rays, const Eigen::Matrix4d& T_ir_view, const cv::Mat1f& z,
                      const cv::Mat3d& depth_rays, const cv::Mat1d& depth_truth) {
  cv::Mat1b seen(z.size(), uchar(0));
  const Camera& ir = rig.cameras.at("ir");
  const Eigen::Vector2d shift(rig.depth->shift_u_px, rig.depth->shift_v_px);
  for (int v = 0; v < z.rows; ++v) {
    for (int u = 0; u < z.cols; ++u) {
      if (!(z(v, u) > 0)) continue;
      const cv::Vec3d& r = rays(v, u);
      const Eigen::Vector3d X = ApplyTransform(T_ir_view, z(v, u) * Eigen::Vector3d(r[0], r[1], r[2]));
      Eigen::Vector2d p;
      if (!(X.z() > 0) || !ir.Project(X, &p)) continue;
      const Eigen::Vector2d q = p - shift;
      const int qu = static_cast<int>(std::lround(q.x())), qv = static_cast<int>(std::lround(q.y()));
      if (qu < 0 || qv < 0 || qu >= depth_truth.cols || qv >= depth_truth.rows) continue;
      const double zd = depth_truth(qv, qu);
      // Seen when the depth pixel's ray passes within 1.5 pixels of the point (a distorted pinhole model
      // folds far-off points back into the image) and it sees this point (within 1%), not a nearer one.
      const cv::Vec3d& dr = depth_rays(qv, qu);
      const double off = std::hypot(dr[0] - X.x() / X.z(), dr[1] - X.y() / X.z()) * ir.fx();
      if (zd > 0 && off < 1.5 && std::abs(zd - X.z()) <= 0.01 * X.z()) seen(v, u) = 1;
    }
  }
  return seen;
}

cv::Mat RenderBoardImage(const Camera& cam, const Eigen::Matrix4d& T_cam_board, const BoardSpec& board,
                         const ImageSettings& settings, uint64_t noise_seed) {
  return RenderWithRays(PixelCornerRays(cam), T_cam_board, board, settings, noise_seed, kNoPanel);
}

cv::Mat1d TrueDepthMap(const RigCalibration& rig, const DepthSimulation& sim, const BoardSpec& board,
                       const Eigen::Matrix4d* T_ir_board, const Eigen::Vector4d* wall_plane, cv::Mat1b* surface_id) {
  return TrueDepthWithRays(DepthPixelRays(rig), Eigen::Matrix4d::Identity(), sim, board, T_ir_board, wall_plane, true, surface_id);
}

cv::Mat1w MeasureDepth(const cv::Mat1d& true_mm, const cv::Mat1b& surface_id, const DepthCalibration& model,
                       const DepthSimulation& sim, uint64_t noise_seed) {
  std::mt19937_64 gen(noise_seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  cv::Mat1b edge(true_mm.size(), uchar(0));
  if (sim.edge_dropout_px > 0) {
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * sim.edge_dropout_px + 1, 2 * sim.edge_dropout_px + 1));
    cv::Mat1b hi, lo;
    cv::dilate(surface_id, hi, kernel);
    cv::erode(surface_id, lo, kernel);
    edge = hi != lo;
  }
  cv::Mat1w raw(true_mm.size(), static_cast<uint16_t>(model.measurement.invalid));
  const DepthCorrector corrector = model.Corrector();
  for (int v = 0; v < true_mm.rows; ++v) {
    for (int u = 0; u < true_mm.cols; ++u) {
      const double z = true_mm(v, u);
      // Draw the noise for every pixel, so that holes do not shift the noise of the others.
      const double n = normal(gen);
      const double hole = uni(gen);
      if (!(z > 0) || edge(v, u) || hole < sim.hole_fraction) continue;
      double zm;
      if (!corrector.Measured(model.D(u, v), z, &zm)) continue;
      // Disparity noise is in disparity units (the sensor's own), depth noise in mm growing with Z^2.
      const bool disparity = model.measurement.encoding == DepthEncoding::kKinectDisparity;
      const double sigma = disparity ? sim.noise_disparity : sim.SigmaMm(z);
      const double value = std::round(model.measurement.Raw(zm + sigma * n));
      if (value < 1 || value > 65535 || !model.measurement.IsMeasurement(static_cast<int>(value))) continue;
      if (disparity && model.measurement.invalid > 0 && value >= model.measurement.invalid) continue;  // beyond the 11 bits
      raw(v, u) = static_cast<uint16_t>(value);
    }
  }
  for (int v = 0; v < raw.rows; ++v)
    for (int u = std::max(0, raw.cols - sim.dead_right_columns); u < raw.cols; ++u) raw(v, u) = static_cast<uint16_t>(model.measurement.invalid);
  return raw;
}

// The frames Scenario::inconsistent makes inconsistent, and how: per kind, a share of the board
// frames where that kind shows (the board fully in the ir view for depth kinds, in right's for
// right_pose), disjoint across kinds. Fills the per-frame pose overrides and `sim->inconsistent`.
struct Inconsistencies {
  std::map<int, Eigen::Matrix4d> depth_pose;  // frame -> T_left_board the depth map shows
  std::map<int, Eigen::Matrix4d> right_pose;  // frame -> T_left_board the right camera sees
  std::set<int> foreground;
};

Inconsistencies ChooseInconsistencies(const Scenario& sc, uint64_t seed, SimulatedDataset* sim) {
  Inconsistencies out;
  const InconsistentFrames& ic = sc.inconsistent;
  const int frames = static_cast<int>(sim->board_poses.size());
  if (!(ic.share > 0) || frames == 0) return out;
  std::mt19937_64 gen(SubSeed(seed, 4));
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto random_move = [&](double max_turn_deg) {
    Eigen::Vector3d dir(uniform(gen) - 0.5, uniform(gen) - 0.5, uniform(gen) - 0.5);
    dir.normalize();
    const double len = ic.moved_min_mm + uniform(gen) * (ic.moved_max_mm - ic.moved_min_mm);
    Eigen::Vector3d axis(uniform(gen) - 0.5, uniform(gen) - 0.5, uniform(gen) - 0.5);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(uniform(gen) * max_turn_deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
    return MakeTransform(R, len * dir);
  };
  std::vector<int> order(frames);
  for (int f = 0; f < frames; ++f) order[f] = f;
  std::shuffle(order.begin(), order.end(), gen);
  const int per_kind = std::max(1, static_cast<int>(std::lround(ic.share * frames)));
  std::set<int> used;
  for (const std::string& kind : ic.kinds) {
    const bool depth_kind = kind != "right_pose";
    if (depth_kind && !(sc.rig.depth && sc.rig.Has("ir"))) continue;
    if (!depth_kind && !sc.rig.Has("right")) continue;
    const std::string cam = depth_kind ? "ir" : "right";
    int chosen = 0;
    for (int f : order) {
      if (chosen == per_kind) break;
      if (used.count(f)) continue;
      const Eigen::Matrix4d& T = sim->board_poses[f];
      if (!FullyVisible(sc.rig.cameras.at(cam), sc.rig.CameraFromLeft(cam) * T, sc.board)) continue;
      if (kind == "right_pose") {
        // Moved about the board's centre (in left), still fully in right's view: retried a few times.
        bool ok = false;
        for (int attempt = 0; attempt < 30 && !ok; ++attempt) {
          const Eigen::Matrix4d moved = random_move(5.0) * T;
          if (FullyVisible(sc.rig.cameras.at("right"), sc.rig.CameraFromLeft("right") * moved, sc.board)) {
            out.right_pose[f] = moved;
            ok = true;
          }
        }
        if (!ok) continue;
      } else if (kind == "moved_depth") {
        out.depth_pose[f] = random_move(0.0) * T;
      } else {
        out.foreground.insert(f);
      }
      used.insert(f);
      sim->inconsistent[sim->board_stems[f]] = kind;
      ++chosen;
    }
  }
  return out;
}

// An object at 60% of the board's distance over a disc of the board (a third of its extent across)
// in the depth image: `z` (true depth, mm) and `id` are painted.
void PaintForeground(const Scenario& sc, const Eigen::Matrix4d& T_ir_board, cv::Mat1d* z, cv::Mat1b* id) {
  const Camera& ir = sc.rig.cameras.at("ir");
  const double su = sc.rig.depth->shift_u_px, sv = sc.rig.depth->shift_v_px;
  const std::vector<Eigen::Vector3d> corners = sc.board.Corners();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& c : corners) centre += c;
  centre /= static_cast<double>(corners.size());
  Eigen::Vector2d pc, p0, p1;
  const Eigen::Vector3d Xc = ApplyTransform(T_ir_board, centre);
  if (!ir.Project(Xc, &pc) || !ir.Project(ApplyTransform(T_ir_board, corners.front()), &p0) ||
      !ir.Project(ApplyTransform(T_ir_board, corners.back()), &p1))
    return;
  const double radius = (p1 - p0).norm() / 6.0;
  const double fg = 0.6 * Xc.z();
  // Depth pixel (u, v) sees IR pixel (u + shift_u, v + shift_v) (docs/conventions.md).
  const cv::Point2d c(pc.x() - su, pc.y() - sv);
  for (int v = std::max(0, static_cast<int>(c.y - radius)); v <= std::min(z->rows - 1, static_cast<int>(c.y + radius)); ++v)
    for (int u = std::max(0, static_cast<int>(c.x - radius)); u <= std::min(z->cols - 1, static_cast<int>(c.x + radius)); ++u)
      if (std::hypot(u - c.x, v - c.y) <= radius) (*z)(v, u) = fg, (*id)(v, u) = 2;
}

SimulatedDataset Simulate(const Scenario& sc, uint64_t seed, const SimulateOptions& options) {
  SimulatedDataset sim;
  sim.scenario = sc;
  sim.seed = seed;
  sim.truth = sc.rig;
  sim.spec.board = sc.board;
  for (const auto& [name, cam] : sc.rig.cameras) sim.spec.cameras[name] = {cam.model, cam.width, cam.height, {}};
  sim.spec.has_depth = sc.rig.depth.has_value();
  if (sc.rig.depth) sim.spec.depth = sc.rig.depth->measurement;

  std::mt19937_64 gen(SubSeed(seed, 1));
  if (sc.board_frames.layout == "hemisphere") {
    HemispherePoses(sc, gen, &sim.board_poses, &sim.board_stems);
  } else {
    sim.board_poses = RandomBoardPoses(sc, gen);
    for (size_t i = 0; i < sim.board_poses.size(); ++i)
      sim.board_stems.push_back(Stem("", static_cast<int>(i), static_cast<int>(sim.board_poses.size())));
  }
  if (sc.rig.depth) {
    sim.wall_planes = WallPlanes(sc, gen);
    for (size_t i = 0; i < sim.wall_planes.size(); ++i)
      sim.wall_stems.push_back(Stem("w", static_cast<int>(i), static_cast<int>(sim.wall_planes.size())));
  }

  const Inconsistencies bad = ChooseInconsistencies(sc, seed, &sim);
  // The board pose a camera or the depth map shows in frame f (the true one unless made inconsistent).
  auto pose_for = [&](const std::string& sensor, size_t f) -> Eigen::Matrix4d {
    const auto& over = sensor == "right" ? bad.right_pose : sensor == "depth" ? bad.depth_pose : std::map<int, Eigen::Matrix4d>();
    const auto it = over.find(static_cast<int>(f));
    return it != over.end() ? it->second : sim.board_poses[f];
  };

  // Exact and (observation level) noisy corners of every fully visible board.
  const std::vector<Eigen::Vector3d> corners = sc.board.Corners();
  for (size_t f = 0; f < sim.board_poses.size(); ++f) {
    for (const auto& [name, cam] : sc.rig.cameras) {
      if (name == "ir" && !sc.ir_images) continue;  // a depth-only sensor
      const Eigen::Matrix4d T = sc.rig.CameraFromLeft(name) * pose_for(name, f);
      if (!FullyVisible(cam, T, sc.board)) continue;
      CornerObservation exact{name, sim.board_stems[f], {}, {}};
      for (int i = 0; i < sc.board.NumCorners(); ++i) {
        Eigen::Vector2d px;
        CHECK(cam.Project(ApplyTransform(T, corners[i]), &px));
        exact.ids.push_back(i);
        exact.points.push_back(px);
      }
      if (sc.level == SimulationLevel::kObservations) {
        std::mt19937_64 g(SubSeed(seed, 2, f, std::hash<std::string>{}(name)));
        std::normal_distribution<double> normal(0.0, sc.pixel_noise_px);
        CornerObservation noisy = exact;
        for (auto& p : noisy.points) {
          const double du = normal(g);
          const double dv = normal(g);
          p += Eigen::Vector2d(du, dv);
        }
        sim.corners.push_back(noisy);
      }
      sim.true_corners.push_back(std::move(exact));
    }
  }

  // Work items: one image per (frame, camera) at image level, one depth map per board and wall frame.
  struct Job {
    std::string sensor, stem;
    int frame;
  };
  std::vector<Job> jobs;
  if (sc.level == SimulationLevel::kImage)
    for (size_t f = 0; f < sim.board_poses.size(); ++f)
      for (const auto& [name, cam] : sc.rig.cameras)
        if (name != "ir" || sc.ir_images) jobs.push_back({name, sim.board_stems[f], static_cast<int>(f)});
  if (sc.rig.depth) {
    for (size_t f = 0; f < sim.board_poses.size(); ++f) jobs.push_back({"depth", sim.board_stems[f], static_cast<int>(f)});
    for (size_t w = 0; w < sim.wall_planes.size(); ++w) jobs.push_back({"wall", sim.wall_stems[w], static_cast<int>(w)});
  }
  std::map<std::string, cv::Mat3d> corner_rays;
  if (sc.level == SimulationLevel::kImage)
    for (const auto& [name, cam] : sc.rig.cameras) corner_rays[name] = PixelCornerRays(cam);
  cv::Mat3d depth_rays;
  if (sc.rig.depth) depth_rays = DepthPixelRays(sc.rig);
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  const TruthViews view_rays = MakeTruthViews(sc, options, &sim);

  std::vector<cv::Mat> results(jobs.size());
  std::vector<std::map<std::string, ViewDepthTruth>> view_results(jobs.size());
  std::atomic<int> done{0};
  ParallelFor(static_cast<int>(jobs.size()), [&](int j) {
    const Job& job = jobs[j];
    const uint64_t noise_seed = SubSeed(seed, 3, j, std::hash<std::string>{}(job.sensor));
    if (job.sensor == "depth" || job.sensor == "wall") {
      cv::Mat1b id;
      cv::Mat1d z;
      if (job.sensor == "depth") {
        const Eigen::Matrix4d T_ir_board = sc.rig.CameraFromLeft("ir") * pose_for("depth", job.frame);
        z = TrueDepthWithRays(depth_rays, I, sc.depth, sc.board, &T_ir_board, nullptr, true, &id);
        if (bad.foreground.count(job.frame)) PaintForeground(sc, T_ir_board, &z, &id);
      } else {
        z = TrueDepthWithRays(depth_rays, I, sc.depth, sc.board, nullptr, &sim.wall_planes[job.frame], true, &id);
      }
      results[j] = MeasureDepth(z, id, *sc.rig.depth, sc.depth, noise_seed);
      for (const auto& [view, rays_and_pose] : view_rays) {
        const Eigen::Matrix4d T_ir_board =
            job.sensor == "depth" ? Eigen::Matrix4d(sc.rig.CameraFromLeft("ir") * sim.board_poses[job.frame]) : Eigen::Matrix4d();
        view_results[j][view] = ViewTruthWithRays(sc.rig, sc.depth, sc.board, rays_and_pose.first, rays_and_pose.second,
                                                  job.sensor == "depth" ? &T_ir_board : nullptr,
                                                  job.sensor == "wall" ? &sim.wall_planes[job.frame] : nullptr, depth_rays, z);
      }
    } else {
      const Eigen::Matrix4d T = sc.rig.CameraFromLeft(job.sensor) * pose_for(job.sensor, job.frame);
      results[j] = RenderWithRays(corner_rays.at(job.sensor), T, sc.board, sc.image, noise_seed, sc.depth.panel_mm);
      if (job.sensor == "ir" && sc.image.ir_bits == 16) results[j] = SixteenBitIr(results[j], sc.image, noise_seed + 1);
    }
    const int n = ++done;
    if (options.progress) options.progress(n, static_cast<int>(jobs.size()));
  }, options.threads);
  for (size_t j = 0; j < jobs.size(); ++j) {
    sim.images[jobs[j].sensor][jobs[j].stem] = results[j];
    for (auto& [view, truth] : view_results[j]) sim.view_truth[view][jobs[j].stem] = std::move(truth);
  }
  SimulateSphereFrames(sc, seed, &sim);
  SimulateSceneFrames(sc, seed, options, &sim);
  return sim;
}

void WriteGroundTruth(const SimulatedDataset& sim, const std::string& path) {
  WriteCalibration(path, sim.truth, [&](cv::FileStorage& fs) {
    fs << "board_stems" << "[";
    for (const auto& s : sim.board_stems) fs << s;
    fs << "]";
    fs << "board_poses" << "[";
    for (const auto& T : sim.board_poses) fs << ToCvMat(T);
    fs << "]";
    fs << "wall_stems" << "[";
    for (const auto& s : sim.wall_stems) fs << s;
    fs << "]";
    cv::Mat planes(static_cast<int>(sim.wall_planes.size()), 4, CV_64F);
    for (size_t i = 0; i < sim.wall_planes.size(); ++i)
      for (int k = 0; k < 4; ++k) planes.at<double>(static_cast<int>(i), k) = sim.wall_planes[i](k);
    if (!sim.wall_planes.empty()) fs << "wall_planes" << planes;
    if (!sim.scene_stems.empty()) {  // scene frames (no board): the true depth is in ground_truth/<view>/
      fs << "scene_stems" << "[";
      for (const auto& s : sim.scene_stems) fs << s;
      fs << "]";
    }
    if (!sim.inconsistent.empty()) {
      // What a frame rejection should find (stem: kind), for people checking rigcal on this dataset.
      fs << "inconsistent_frames" << "{";
      for (const auto& [stem, kind] : sim.inconsistent) fs << "f" + stem << kind;
      fs << "}";
    }
    const Scenario& sc = sim.scenario;
    fs << "noise" << "{";
    fs << "scenario" << sc.name << "seed" << std::to_string(sim.seed);
    fs << "level" << (sc.level == SimulationLevel::kImage ? "image" : "observations");
    if (sc.level == SimulationLevel::kImage) {
      fs << "image_noise_grey" << sc.image.noise_grey << "image_blur_px" << sc.image.blur_px
         << "image_supersample" << sc.image.supersample;
    } else {
      fs << "pixel_noise_px" << sc.pixel_noise_px;
    }
    if (sc.rig.depth) {
      fs << "depth_noise_mm" << sc.depth.noise_mm << "depth_noise_mm_at_1m" << sc.depth.noise_mm_at_1m
         << "depth_hole_fraction" << sc.depth.hole_fraction << "depth_edge_dropout_px" << sc.depth.edge_dropout_px;
    }
    fs << "}";
  });
}

GroundTruth ReadGroundTruth(const std::string& path) {
  GroundTruth gt;
  gt.calib = ReadCalibration(path);
  cv::FileStorage fs = OpenForReading(path, "ground truth");
  for (const auto& n : fs["board_stems"]) gt.board_stems.push_back(static_cast<std::string>(n));
  int i = 0;
  for (const auto& n : fs["board_poses"]) gt.board_poses.push_back(ReadTransformNode(n, path, "board_poses[" + std::to_string(i++) + "]"));
  if (gt.board_poses.size() != gt.board_stems.size()) throw Error(path, "board_poses and board_stems differ in length");
  for (const auto& n : fs["wall_stems"]) gt.wall_stems.push_back(static_cast<std::string>(n));
  if (!fs["wall_planes"].empty()) {
    cv::Mat P = ReadMatNode(fs["wall_planes"], path, "wall_planes");
    if (P.cols != 4 || P.rows != static_cast<int>(gt.wall_stems.size()))
      throw Error(path, "wall_planes must be N x 4 with N = number of wall_stems");
    for (int r = 0; r < P.rows; ++r)
      gt.wall_planes.emplace_back(P.at<double>(r, 0), P.at<double>(r, 1), P.at<double>(r, 2), P.at<double>(r, 3));
  }
  return gt;
}

void WriteSimulatedDataset(const SimulatedDataset& sim, const std::string& dir, bool overwrite) {
  if (fs::exists(dir) && !fs::is_directory(dir)) throw Error(dir, "exists and is not a directory");
  if (fs::is_directory(dir) && !fs::is_empty(dir)) {
    if (!overwrite) throw Error(dir, "exists and is not empty (use --overwrite to replace the dataset in it)");
    for (const char* sub : {"left", "right", "ir", "depth", "wall", "ground_truth"}) fs::remove_all(fs::path(dir) / sub);
    for (const char* file : {"dataset.yaml", "corners.yaml", "spheres.yaml", "ground_truth.yaml"}) fs::remove(fs::path(dir) / file);
  }
  MakeDirectories(dir);
  {
    cv::FileStorage out(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    out << "board" << "{" << "type" << "chessboard" << "cols" << sim.spec.board.cols << "rows" << sim.spec.board.rows
        << "square_mm" << sim.spec.board.square_mm << "}";
    out << "cameras" << "{";
    for (const auto& [name, cam] : sim.spec.cameras)
      out << name << "{" << "model" << CameraModelName(cam.model) << "width" << cam.width << "height" << cam.height << "}";
    out << "}";
    if (sim.spec.has_depth) {
      const DepthMeasurement& m = sim.spec.depth;
      out << "depth" << "{" << "unit_mm" << m.unit_mm;
      if (m.encoding != DepthEncoding::kDepthMm) out << "encoding" << DepthEncodingName(m.encoding);
      if (m.invalid != 0) out << "invalid" << m.invalid;
      out << "}";
    }
    if (sim.spec.sphere_radius_mm > 0) out << "sphere" << "{" << "radius_mm" << sim.spec.sphere_radius_mm << "}";
    WriteFileAtomically((fs::path(dir) / "dataset.yaml").string(), out.releaseAndGetString());
  }
  std::vector<std::pair<std::string, const cv::Mat*>> files;
  for (const auto& [sensor, frames] : sim.images) {
    MakeDirectories((fs::path(dir) / sensor).string());
    for (const auto& [stem, img] : frames) files.emplace_back((fs::path(dir) / sensor / (stem + ".png")).string(), &img);
  }
  // View truth: ground_truth/<view>/<stem>.tiff (float mm) and <stem>_mask.png (surface id + 128 if seen by depth).
  std::vector<cv::Mat> masks;
  for (const auto& [view, frames] : sim.view_truth)
    for (const auto& [stem, t] : frames) masks.push_back(t.surface_id + t.seen_by_depth * 128);
  size_t k = 0;
  for (const auto& [view, frames] : sim.view_truth) {
    const fs::path sub = fs::path(dir) / "ground_truth" / view;
    MakeDirectories(sub.string());
    for (const auto& [stem, t] : frames) {
      files.emplace_back((sub / (stem + ".tiff")).string(), &t.depth_mm);
      files.emplace_back((sub / (stem + "_mask.png")).string(), &masks[k++]);
    }
  }
  if (sim.truth_rectification) WriteRectification((fs::path(dir) / "ground_truth" / "rectification.yaml").string(), *sim.truth_rectification);
  ParallelFor(static_cast<int>(files.size()), [&](int i) { WriteImageAtomically(files[i].first, *files[i].second); });
  if (!sim.corners.empty()) WriteCorners((fs::path(dir) / "corners.yaml").string(), sim.spec.board, sim.corners);
  // At image level the outlines are found in the images (no spheres.yaml: io/calibration_input.h).
  if (sim.spec.sphere_radius_mm > 0 && !sim.spheres.empty()) WriteSpheres((fs::path(dir) / "spheres.yaml").string(), sim.spheres);
  WriteGroundTruth(sim, (fs::path(dir) / "ground_truth.yaml").string());
}

cv::Mat FinishImage(cv::Mat1f img, const ImageSettings& is, uint64_t noise_seed) {
  if (is.blur_px > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), is.blur_px);
  if (is.noise_grey > 0) {
    cv::Mat1f noise(img.size());
    cv::RNG rng(noise_seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, is.noise_grey);
    img += noise;
  }
  cv::Mat out;
  img.convertTo(out, CV_8U);  // rounds and saturates
  return out;
}

}  // namespace rigcal
