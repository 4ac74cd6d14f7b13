#include "solver/sphere/disparity_start.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <ceres/ceres.h>

#include "io/error.h"
#include "residuals/sphere.h"
#include "residuals/sphere_depth_residual.h"
#include "solver/sphere/sphere_features.h"

namespace rigcal {

namespace {

constexpr int kPixelsPerBall = 300;

struct Ball {
  std::vector<BallPixel> pixels;
  double centre[3] = {0, 0, 0};
};

// Each depth map's ball under the neutral conversion: a region the size of a ball 0.4-1.6 times the
// known one (the neutral conversion's scale error at 1-3.5 m), its radius free, the centre a start.
// *span: the range of the balls' mean measurements.
std::vector<Ball> FindBalls(const CalibrationInput& in, const Camera& cam, const DepthCorrector& to_mm, double* span) {
  BallSearch s;
  s.radius_mm = in.spec.sphere_radius_mm;
  s.radius_tolerance = 0.6;
  s.hold_radius = false;
  s.max_area_factor = 8.0;
  std::vector<Ball> balls;
  double dmin = 1e300, dmax = -1e300;
  for (const auto& [stem, raw] : in.sphere_depth) {
    std::string why;
    const cv::Mat1d z = DepthMapMm(raw, in.spec.depth, &to_mm, &why);
    if (z.empty()) continue;
    const BallInDepth found = FindBallInDepthMm(z, cam, s, std::hash<std::string>{}(stem));
    if (!found.problem.empty()) continue;
    Ball b;
    for (int i = 0; i < 3; ++i) b.centre[i] = found.fit.centre(i);
    const size_t step = std::max<size_t>(1, found.pixels.size() / kPixelsPerBall);
    double mean = 0;
    for (size_t i = 0; i < found.pixels.size(); i += step) {
      const int u = static_cast<int>(found.pixels[i].x()), v = static_cast<int>(found.pixels[i].y());
      b.pixels.push_back({static_cast<double>(u), static_cast<double>(v), in.spec.depth.Value(raw(v, u))});
      mean += b.pixels.back().measured;
    }
    mean /= b.pixels.size();
    dmin = std::min(dmin, mean), dmax = std::max(dmax, mean);
    balls.push_back(std::move(b));
  }
  *span = balls.empty() ? 0.0 : dmax - dmin;
  return balls;
}

// One solve over the model's free parameters and the centres; rays that graze the ball at its
// current centre are left out. Returns the residuals' robust sigma in measurement units.
double Solve(const std::vector<Ball>& balls, std::vector<Ball>* centres, const Camera& cam, double radius, const DepthModel& model,
             const DepthGauge& g, std::vector<double>* solve, double sigma) {
  ceres::Problem P;
  std::vector<double> k = cam.params;
  double dr[3] = {0, 0, 0}, t[3] = {0, 0, 0};
  std::vector<ceres::ResidualBlockId> ids;
  for (size_t b = 0; b < balls.size(); ++b) {
    double* c = (*centres)[b].centre;
    const Eigen::Vector3d C(c[0], c[1], c[2]);
    for (const BallPixel& p : balls[b].pixels) {
      const Eigen::Vector3d ray((p.u - cam.cx()) / cam.fx(), (p.v - cam.cy()) / cam.fy(), 1.0);
      if (!RayAwayFromRim(ray, C, radius)) continue;
      auto* cf = new BallMeasurementCost(p, radius, sigma, Eigen::Matrix3d::Identity(), model, g);
      ids.push_back(P.AddResidualBlock(cf, new ceres::HuberLoss(3.0), k.data(), dr, t, c, solve->data()));
    }
  }
  if (ids.empty()) return -1.0;  // every ray grazes its ball: nothing to fit
  P.SetParameterBlockConstant(k.data());
  P.SetParameterBlockConstant(dr);
  P.SetParameterBlockConstant(t);
  const std::vector<int> held = HeldWithoutPattern(model, g.encoding);
  if (static_cast<int>(held.size()) == static_cast<int>(solve->size())) P.SetParameterBlockConstant(solve->data());
  else if (!held.empty()) P.SetManifold(solve->data(), new ceres::SubsetManifold(static_cast<int>(solve->size()), held));
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_SCHUR;
  o.max_num_iterations = 100;
  ceres::Solver::Summary s;
  ceres::Solve(o, &P, &s);
  std::vector<double> e;
  for (auto id : ids) {
    double r = 0;
    if (P.EvaluateResidualBlock(id, false, nullptr, &r, nullptr)) e.push_back(std::abs(r) * sigma);
  }
  if (e.empty()) return -1.0;
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return std::max(1e-3, 1.4826 * e[e.size() / 2]);
}

}  // namespace

DisparityStart StartDisparityModel(const CalibrationInput& in, const Camera& depth_camera, const DepthModel& model) {
  const DepthEncoding e = in.spec.depth.encoding;
  DisparityStart out;
  const std::vector<double> neutral = model.Identity(e);
  double span = 0;
  std::vector<Ball> balls = FindBalls(in, depth_camera, DepthCorrector(model, e, neutral), &span);
  if (balls.size() < 5)
    throw Error(in.source, "the disparity conversion's start needs the ball in at least 5 depth maps, found it in " +
                               std::to_string(balls.size()));
  if (span < 10.0)
    throw Error(in.source, "the balls' disparities span " + std::to_string(span) +
                               " units: too few distances to start the disparity conversion (place the ball nearer and farther)");
  const DepthGauge g = model.MakeGauge(neutral, e);
  std::vector<double> solve(model.NumSolveParams(e));
  double k = 1.0;
  model.ToSolve(g, neutral, solve.data(), &k);
  std::vector<Ball> centres = balls;
  double sigma = 1.0;
  std::ostringstream log;
  for (int pass = 0; pass < 2; ++pass) {
    sigma = Solve(balls, &centres, depth_camera, in.spec.sphere_radius_mm, model, g, &solve, sigma);
    if (!(sigma > 0)) throw Error(in.source, "the disparity conversion's start found no ray that meets a ball away from its rim");
    log << "disparity start pass " << pass + 1 << ": " << balls.size() << " balls, noise " << sigma << " " << in.spec.depth.Unit() << "\n";
  }
  out.params = model.FromSolve(g, solve.data(), 1.0);
  out.balls = static_cast<int>(balls.size());
  out.noise = sigma;
  log << "disparity start:";
  const std::vector<std::string> names = model.FileParamNames(e);
  for (size_t i = 0; i < names.size(); ++i) log << " " << names[i] << " " << out.params[i];
  log << "\n";
  out.log = log.str();
  return out;
}

}  // namespace rigcal
