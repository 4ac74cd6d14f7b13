// Sphere frames of the simulator (Scenario::sphere_frames, issue 28): ball centres, outline points at
// observation level or the ball rendered into every camera's image at image level, and the ball's
// surface in the depth map, measured as the board frames' depth is.
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "io/depth_rays.h"
#include "io/error.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "residuals/sphere.h"

namespace rigcal {

namespace {

// Is the whole ball inside the camera's image (its outline `margin_px` inside) and in front of it?
bool BallVisible(const Camera& cam, const Eigen::Vector3d& c, double r, double margin_px = 3.0) {
  if (!(c.z() > r)) return false;
  const auto outline = SphereOutline(cam, c, r, 36);
  if (outline.size() != 36) return false;
  for (const auto& p : outline)
    if (!cam.InImage(p, margin_px)) return false;
  return true;
}

Eigen::Vector3d DrawCentre(const Scenario& sc, std::mt19937_64& gen) {
  const SphereFrameSettings& s = sc.sphere_frames;
  std::uniform_real_distribution<double> uni(0, 1);
  if (s.layout == "cube")
    return Eigen::Vector3d((uni(gen) - 0.5) * s.side_mm, (uni(gen) - 0.5) * s.side_mm, s.distance_mm + (uni(gen) - 0.5) * s.side_mm);
  const Camera& left = sc.rig.cameras.at("left");
  Eigen::Vector3d ray;
  if (!left.Unproject(Eigen::Vector2d(uni(gen) * left.width, uni(gen) * left.height), &ray)) return Eigen::Vector3d::Zero();
  return ray.normalized() * (s.min_mm + uni(gen) * (s.max_mm - s.min_mm));
}

// True depth (mm, z in the ir frame) of the ball's near surface along each depth ray; the
// fronto-parallel background elsewhere. id: 1 ball, 2 background.
cv::Mat1d BallDepth(const cv::Mat3d& rays, const Eigen::Vector3d& c, double r, const DepthSimulation& sim, cv::Mat1b* id) {
  cv::Mat1d z(rays.size(), 0.0);
  *id = cv::Mat1b(rays.size(), uchar(0));
  for (int v = 0; v < rays.rows; ++v)
    for (int u = 0; u < rays.cols; ++u) {
      const cv::Vec3d& rv = rays(v, u);
      if (std::isnan(rv[0])) continue;
      const Eigen::Vector3d d(rv[0], rv[1], rv[2]);
      // |t d - c|^2 = r^2, the nearer root; d has z = 1, so t is the depth.
      const double a = d.squaredNorm(), b = d.dot(c), disc = b * b - a * (c.squaredNorm() - r * r);
      double t = 0;
      uchar which = 0;
      if (disc >= 0) {
        t = (b - std::sqrt(disc)) / a;
        which = 1;
      } else {
        t = sim.background_mm;
        which = 2;
      }
      if (!(t >= sim.min_mm && t <= sim.max_mm)) continue;
      z(v, u) = t;
      (*id)(v, u) = which;
    }
  return z;
}

}  // namespace

cv::Mat RenderBallImage(const Camera& cam, const Eigen::Vector3d& c, double r, const ImageSettings& is, uint64_t noise_seed) {
  cv::Mat1f img(cam.height, cam.width, static_cast<float>(is.background));
  // Only pixels near the ball are supersampled: its outline's bounding box and a margin.
  const auto outline = SphereOutline(cam, c, r, 360);
  double u0 = cam.width, v0 = cam.height, u1 = -1, v1 = -1;
  for (const auto& p : outline) u0 = std::min(u0, p.x()), v0 = std::min(v0, p.y()), u1 = std::max(u1, p.x()), v1 = std::max(v1, p.y());
  const int ss = std::max(1, is.supersample);
  // Evenly lit, one grey level (ImageSettings::white) on the background. Lit from the camera, a matte
  // ball darkens towards its rim, and the detector's gradient peak moved inwards: 0.28 px on an
  // outline of 25.5 px (1.1% of the ball's size, so 1.1% of its distance) with brightness
  // 0.7 + 0.3 cos(incidence) (tests/io/detect_sphere_test.cc). Not modelled yet (docs/spheres.md).
  for (int v = std::max(0, static_cast<int>(v0) - 3); v <= std::min(cam.height - 1, static_cast<int>(v1) + 3); ++v)
    for (int u = std::max(0, static_cast<int>(u0) - 3); u <= std::min(cam.width - 1, static_cast<int>(u1) + 3); ++u) {
      double sum = 0;
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) {
          Eigen::Vector3d d;
          if (!cam.Unproject(Eigen::Vector2d(u - 0.5 + (i + 0.5) / ss, v - 0.5 + (j + 0.5) / ss), &d)) {
            sum += is.background;
            continue;
          }
          const double a = d.squaredNorm(), b = d.dot(c), disc = b * b - a * (c.squaredNorm() - r * r);
          if (disc < 0) {
            sum += is.background;
            continue;
          }
          sum += is.white;
        }
      img(v, u) = static_cast<float>(sum / (ss * ss));
    }
  return FinishImage(img, is, noise_seed);
}

void SimulateSphereFrames(const Scenario& sc, uint64_t seed, SimulatedDataset* sim) {
  const SphereFrameSettings& s = sc.sphere_frames;
  if (s.count <= 0) return;
  const Camera& left = sc.rig.cameras.at("left");
  const Camera& ir = sc.rig.cameras.at("ir");
  const Eigen::Matrix4d T_ir_left = sc.rig.CameraFromLeft("ir");
  std::mt19937_64 gen(seed * 0x9E3779B97F4A7C15ULL + 77);
  for (int k = 0; k < s.count; ++k) {
    bool placed = false;
    for (int attempt = 0; attempt < 5000 && !placed; ++attempt) {
      const Eigen::Vector3d c = DrawCentre(sc, gen);
      if (!BallVisible(left, c, s.radius_mm) || !BallVisible(ir, ApplyTransform(T_ir_left, c), s.radius_mm)) continue;
      sim->sphere_centres.push_back(c);
      placed = true;
    }
    if (!placed)
      throw Error(sc.path, "no ball position of sphere frame " + std::to_string(k) +
                               " is inside both the left view and the depth map; check sphere_frames and the cameras");
    char stem[32];
    std::snprintf(stem, sizeof stem, "s%03d", k);
    sim->sphere_stems.push_back(stem);
  }
  sim->spec.sphere_radius_mm = s.radius_mm;
  const double noise = s.outline_noise_px >= 0 ? s.outline_noise_px : sc.pixel_noise_px;
  const cv::Mat3d rays = DepthRayMap(ir, cv::Size(ir.width, ir.height), sc.rig.depth->shift_u_px, sc.rig.depth->shift_v_px, 1);
  for (size_t k = 0; k < sim->sphere_stems.size(); ++k) {
    std::mt19937_64 g(seed * 31 + 1000003ULL * (k + 1));
    std::normal_distribution<double> normal(0.0, noise);
    for (const auto& [name, cam] : sc.rig.cameras) {
      if (name == "ir" && !sc.ir_images) continue;
      const Eigen::Vector3d c_cam = ApplyTransform(sc.rig.CameraFromLeft(name), sim->sphere_centres[k]);
      if (sc.level == SimulationLevel::kImage) {
        sim->images[name][sim->sphere_stems[k]] = RenderBallImage(cam, c_cam, s.radius_mm, sc.image, g());
        continue;
      }
      SphereObservation o{name, sim->sphere_stems[k], SphereOutline(cam, ApplyTransform(sc.rig.CameraFromLeft(name), sim->sphere_centres[k]),
                                                                   s.radius_mm, s.outline_points)};
      for (auto& p : o.points) {
        const double du = normal(g);
        const double dv = normal(g);
        p += Eigen::Vector2d(du, dv);
      }
      sim->spheres.push_back(std::move(o));
    }
    cv::Mat1b id;
    const cv::Mat1d z = BallDepth(rays, ApplyTransform(T_ir_left, sim->sphere_centres[k]), s.radius_mm, sc.depth, &id);
    sim->images["depth"][sim->sphere_stems[k]] = MeasureDepth(z, id, *sc.rig.depth, sc.depth, g());
  }
}

}  // namespace rigcal
