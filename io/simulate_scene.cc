// Scene frames of the simulator (Scenario::scene_frames, issue 29): an ordinary textured scene for the
// stereo pair and the depth sensor, no board. A floor, a back wall (up to scene_frames' far distance,
// beyond the sensor's range), a side wall, and textured panels in front of them inside the sensor's
// view; some panels dark, returning no depth. Rendered by casting every sample's ray into the scene.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "io/depth_rays.h"
#include "io/error.h"
#include "io/parallel.h"
#include "io/simulate.h"
#include "residuals/rigid.h"

namespace rigcal {

namespace {

// A textured plane (left frame, mm): points origin + s e1 + q e2 with |s| <= half_s, |q| <= half_q.
struct Surface {
  Eigen::Vector3d origin, e1, e2, n;
  double half_s = std::numeric_limits<double>::infinity(), half_q = std::numeric_limits<double>::infinity();
  double base = 120, amplitude = 90;  // grey = base + amplitude (2 noise - 1)
  bool returns_depth = true;          // false: dark or specular, the sensor gets nothing back
  uint64_t texture_seed = 0;
};

uint64_t Hash(int64_t x, int64_t y, uint64_t seed) {
  uint64_t h = seed ^ (static_cast<uint64_t>(x) * 0x9e3779b97f4a7c15ull) ^ (static_cast<uint64_t>(y) * 0xc2b2ae3d27d4eb4full);
  h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
  h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
  return h ^ (h >> 31);
}

// Value noise in [0, 1] on a unit lattice, smoothly interpolated.
double ValueNoise(double x, double y, uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  auto at = [&](int64_t a, int64_t b) { return (Hash(a, b, seed) >> 11) * (1.0 / 9007199254740992.0); };
  auto smooth = [](double t) { return t * t * (3 - 2 * t); };
  const double sx = smooth(x - fx), sy = smooth(y - fy);
  const double top = at(ix, iy) + sx * (at(ix + 1, iy) - at(ix, iy));
  const double bottom = at(ix, iy + 1) + sx * (at(ix + 1, iy + 1) - at(ix, iy + 1));
  return top + sy * (bottom - top);
}

// Texture in [0, 1] at surface coordinates (mm): octaves from 600 mm to 6 mm, so a near surface shows
// a fine grain to match on and a far one still has its coarse pattern.
double Texture(double s, double q, uint64_t seed) {
  static constexpr double kWave[] = {600, 240, 96, 38, 15, 6}, kAmp[] = {0.25, 0.20, 0.18, 0.16, 0.14, 0.12};
  double v = 0, total = 0;
  for (int k = 0; k < 6; ++k) {
    v += kAmp[k] * ValueNoise(s / kWave[k], q / kWave[k], seed + 7919 * k);
    total += kAmp[k];
  }
  return std::clamp(0.5 + 1.6 * (v / total - 0.5), 0.0, 1.0);  // the sum's spread stretched back towards [0, 1]
}

struct Scene {
  std::vector<Surface> surfaces;

  // The nearest surface the ray o + t d (t > 0) meets: its index, or -1.
  int Hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* t_hit) const {
    int best = -1;
    double best_t = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < surfaces.size(); ++i) {
      const Surface& s = surfaces[i];
      const double den = s.n.dot(d);
      if (std::abs(den) < 1e-12) continue;
      const double t = s.n.dot(s.origin - o) / den;
      if (!(t > 0) || t >= best_t) continue;
      const Eigen::Vector3d p = o + t * d - s.origin;
      if (std::abs(s.e1.dot(p)) > s.half_s || std::abs(s.e2.dot(p)) > s.half_q) continue;
      best = static_cast<int>(i), best_t = t;
    }
    *t_hit = best_t;
    return best;
  }
  double Grey(int i, const Eigen::Vector3d& p) const {
    const Surface& s = surfaces[static_cast<size_t>(i)];
    const Eigen::Vector3d r = p - s.origin;
    return s.base + s.amplitude * (2 * Texture(s.e1.dot(r), s.e2.dot(r), s.texture_seed) - 1);
  }
};

Surface Plane(const Eigen::Vector3d& origin, const Eigen::Vector3d& e1, const Eigen::Vector3d& e2, uint64_t seed) {
  Surface s;
  s.origin = origin, s.e1 = e1.normalized(), s.e2 = e2.normalized(), s.n = s.e1.cross(s.e2).normalized();
  s.texture_seed = seed;
  return s;
}

// One frame's scene in the left camera's frame (x right, y down, z ahead).
Scene MakeScene(const Scenario& sc, std::mt19937_64& gen) {
  const SceneFrameSettings& st = sc.scene_frames;
  std::uniform_real_distribution<double> uni(0, 1);
  Scene scene;
  const double height = 900 + 600 * uni(gen);  // the rig above the floor
  scene.surfaces.push_back(Plane({0, height, 0}, {1, 0, 0}, {0, 0, 1}, gen()));
  const double back = st.max_mm * (0.6 + 0.4 * uni(gen)), yaw = (uni(gen) - 0.5) * 0.5;
  scene.surfaces.push_back(Plane({0, 0, back}, {std::cos(yaw), 0, std::sin(yaw)}, {0, 1, 0}, gen()));
  const double side = (uni(gen) < 0.5 ? -1 : 1) * (1500 + 2000 * uni(gen));
  scene.surfaces.push_back(Plane({side, 0, 0}, {0, 0, 1}, {0, 1, 0}, gen()));
  // Panels where the sensor sees them: a random pixel of the ir image's central 80%, at a distance
  // uniform in log between the near end and min(4 m, far / 2), turned up to 50 degrees.
  const Camera& ir = sc.rig.cameras.at("ir");
  const Eigen::Matrix4d T_left_ir = InverseTransform(sc.rig.CameraFromLeft("ir"));
  const double far_panel = std::min(4000.0, 0.5 * st.max_mm);
  for (int k = 0; k < st.objects; ++k) {
    Eigen::Vector3d ray;
    if (!ir.Unproject(Eigen::Vector2d((0.1 + 0.8 * uni(gen)) * ir.width, (0.1 + 0.8 * uni(gen)) * ir.height), &ray)) continue;
    const double dist = st.min_mm * std::pow(far_panel / st.min_mm, uni(gen));
    const Eigen::Vector3d c = ApplyTransform(T_left_ir, dist * ray.normalized());
    const double size = std::clamp(0.25 + 0.35 * dist / 1000.0, 0.25, 1.2) * 1000 * (0.6 + 0.8 * uni(gen));
    const double a = (uni(gen) - 0.5) * 1.75, b = (uni(gen) - 0.5) * 1.0;  // about the vertical, then the horizontal axis
    const Eigen::Vector3d e1(std::cos(a), 0, -std::sin(a));
    const Eigen::Vector3d e2 = Eigen::AngleAxisd(b, e1) * Eigen::Vector3d(0, 1, 0);
    Surface p = Plane(c, e1, e2, gen());
    p.half_s = 0.5 * size, p.half_q = 0.5 * size * (0.6 + 0.8 * uni(gen));
    if (uni(gen) < st.dark_share) p.base = 28, p.amplitude = 6, p.returns_depth = false;
    scene.surfaces.push_back(p);
  }
  return scene;
}

// The camera's image of the scene: sample rays interpolated between its pixel corners' rays
// (PixelCornerRays of the camera).
cv::Mat RenderScene(const Scene& scene, const cv::Mat3d& corners, const Eigen::Matrix4d& T_left_cam, const ImageSettings& is, uint64_t seed) {
  const int width = corners.cols - 1, height = corners.rows - 1;
  const Eigen::Matrix3d R = T_left_cam.block<3, 3>(0, 0);
  const Eigen::Vector3d o = T_left_cam.block<3, 1>(0, 3);
  const int ss = std::clamp(is.supersample, 1, 2);
  cv::Mat1f img(height, width, static_cast<float>(is.background));
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const cv::Vec3d &a = corners(v, u), &b = corners(v, u + 1), &c = corners(v + 1, u), &d = corners(v + 1, u + 1);
      if (std::isnan(a[0] + b[0] + c[0] + d[0])) continue;
      double sum = 0;
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) {
          const double x = (i + 0.5) / ss, y = (j + 0.5) / ss;
          const cv::Vec3d r = (1 - y) * ((1 - x) * a + x * b) + y * ((1 - x) * c + x * d);
          const Eigen::Vector3d dir = R * Eigen::Vector3d(r[0], r[1], r[2]);
          double t;
          const int hit = scene.Hit(o, dir, &t);
          sum += hit < 0 ? is.background : scene.Grey(hit, o + t * dir);
        }
      img(v, u) = static_cast<float>(sum / (ss * ss));
    }
  return FinishImage(img, is, seed);
}

// True depth (z along the view's axis, mm; 0 = nothing) along rays with z = 1 of a view at T_left_view,
// the surface (index + 1) per pixel; with `sensor`, dark surfaces and depth outside the range give 0.
cv::Mat1d SceneDepth(const Scene& scene, const cv::Mat3d& rays, const Eigen::Matrix4d& T_left_view, const DepthSimulation* sensor,
                     cv::Mat1b* id) {
  cv::Mat1d z(rays.size(), 0.0);
  *id = cv::Mat1b(rays.size(), uchar(0));
  const Eigen::Matrix3d R = T_left_view.block<3, 3>(0, 0);
  const Eigen::Vector3d o = T_left_view.block<3, 1>(0, 3);
  for (int v = 0; v < rays.rows; ++v)
    for (int u = 0; u < rays.cols; ++u) {
      const cv::Vec3d& r = rays(v, u);
      if (std::isnan(r[0])) continue;
      double t;
      const int hit = scene.Hit(o, R * Eigen::Vector3d(r[0], r[1], r[2]), &t);
      if (hit < 0) continue;
      (*id)(v, u) = static_cast<uchar>(std::min(hit + 1, 127));
      if (sensor && (!scene.surfaces[static_cast<size_t>(hit)].returns_depth || t < sensor->min_mm || t > sensor->max_mm)) continue;
      z(v, u) = t;
    }
  return z;
}

}  // namespace

void SimulateSceneFrames(const Scenario& sc, uint64_t seed, const SimulateOptions& options, SimulatedDataset* sim) {
  const int n = sc.scene_frames.count;
  if (n <= 0) return;
  std::vector<Scene> scenes;
  std::mt19937_64 gen(seed * 0x2545F4914F6CDD1DULL + 29);
  for (int k = 0; k < n; ++k) {
    scenes.push_back(MakeScene(sc, gen));
    char stem[32];
    std::snprintf(stem, sizeof stem, "v%03d", k);
    sim->scene_stems.push_back(stem);
  }
  const Eigen::Matrix4d T_left_ir = InverseTransform(sc.rig.CameraFromLeft("ir"));
  const cv::Mat3d depth_rays = DepthRayMap(sc.rig.cameras.at("ir"), cv::Size(sc.rig.cameras.at("ir").width, sc.rig.cameras.at("ir").height),
                                           sc.rig.depth->shift_u_px, sc.rig.depth->shift_v_px, options.threads);
  const TruthViews views = MakeTruthViews(sc, options, sim);
  const cv::Mat3d corners[2] = {PixelCornerRays(sc.rig.cameras.at("left")), PixelCornerRays(sc.rig.cameras.at("right"))};
  // Jobs: per frame the left image, the right image, and the depth map with the views' truth.
  std::vector<cv::Mat> left(n), right(n), depth(n);
  std::vector<std::map<std::string, ViewDepthTruth>> truth(n);
  ParallelFor(3 * n, [&](int j) {
    const int k = j / 3, what = j % 3;
    const Scene& scene = scenes[static_cast<size_t>(k)];
    const uint64_t s = seed * 1000003ULL + 7919ULL * k + what;
    if (what < 2) {
      const std::string cam = what == 0 ? "left" : "right";
      (what == 0 ? left : right)[k] = RenderScene(scene, corners[what], InverseTransform(sc.rig.CameraFromLeft(cam)), sc.image, s);
      return;
    }
    cv::Mat1b id;
    const cv::Mat1d z = SceneDepth(scene, depth_rays, T_left_ir, &sc.depth, &id);
    depth[k] = MeasureDepth(z, id, *sc.rig.depth, sc.depth, s);
    for (const auto& [view, rays_and_pose] : views) {
      ViewDepthTruth vt;
      cv::Mat1d zv = SceneDepth(scene, rays_and_pose.first, T_left_ir * rays_and_pose.second, nullptr, &vt.surface_id);
      zv.convertTo(vt.depth_mm, CV_32F);
      vt.seen_by_depth = SeenByDepth(sc.rig, rays_and_pose.first, rays_and_pose.second, vt.depth_mm, depth_rays, z);
      truth[k][view] = std::move(vt);
    }
  }, options.threads);
  for (int k = 0; k < n; ++k) {
    const std::string& stem = sim->scene_stems[static_cast<size_t>(k)];
    sim->images["left"][stem] = left[k];
    sim->images["right"][stem] = right[k];
    sim->images["depth"][stem] = depth[k];
    for (auto& [view, t] : truth[k]) sim->view_truth[view][stem] = std::move(t);
  }
}

}  // namespace rigcal
