// The depth residual: its value against the geometry computed by hand, its analytic Jacobians against
// central differences of the residual with the ray and plane caches recomputed at every perturbed
// point (so the caches' linearisation is checked too), for pinhole and fisheye IR cameras, board and
// wall planes, depth in mm and Kinect disparity.
#include "residuals/depth_residual.h"

#include <cmath>
#include <vector>

#include <ceres/loss_function.h>
#include <ceres/rotation.h>
#include <gtest/gtest.h>

#include "residuals/rigid.h"

namespace rigcal {
namespace {

struct Scene {
  CameraModelType ir_model;
  std::vector<double> ir;
  double shift[2] = {3.1, -0.4};
  PoseBlocks ir_left, left_board;
  Eigen::Vector3d wall_m;
  std::vector<double> depth_params;  // solve parameters
  double d[4] = {0.8, 1.1, 0.9, 1.3};
  double d_weight[4] = {0.2, 0.3, 0.1, 0.4};
  int u = 210, v = 150;
};

Scene MakeScene(CameraModelType model, DepthEncoding enc) {
  Scene s;
  s.ir_model = model;
  s.ir = model == CameraModelType::kPinhole ? std::vector<double>{570.3, 571.1, 318.4, 241.7, -0.06, 0.09, 0.0006, -0.0004, -0.04}
                                            : std::vector<double>{330.0, 330.4, 321.6, 238.9, 0.025, -0.008, 0.0015, -0.0002};
  s.ir_left = PoseBlocks::FromMatrix(MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(0.01, -0.02, 0.005)), Eigen::Vector3d(-29, 33, 6)));
  s.left_board = PoseBlocks::FromMatrix(MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(0.3, -0.4, 0.1)), Eigen::Vector3d(-150, -80, 1400)));
  s.wall_m = Eigen::Vector3d(0.05, -0.03, 1.0) / 1800.0;
  s.depth_params = enc == DepthEncoding::kDepthMm ? std::vector<double>{0.3, 0.2} : std::vector<double>{0.3, 0.2, 3.1, -0.0029};
  return s;
}

// Caches at the scene's current values, as solver/joint/depth_geometry_cache.h fills them.
struct Caches {
  DepthRays rays;
  BoardPlanes planes;
};
void Fill(const Scene& s, Caches* c) {
  c->rays.ir_model = s.ir_model;
  c->rays.n_theta = NumIntrinsics(s.ir_model) + 2;
  c->rays.pixels = {Eigen::Vector2i(s.u, s.v), Eigen::Vector2i(s.u + 7, s.v)};
  c->rays.theta0 = s.ir;
  c->rays.theta0.push_back(s.shift[0]);
  c->rays.theta0.push_back(s.shift[1]);
  c->rays.ray.assign(4, 0.0);
  c->rays.jac.assign(4 * c->rays.n_theta, 0.0);
  c->rays.valid.clear();
  for (int i = 0; i < 2; ++i)
    c->rays.valid.push_back(static_cast<char>(DepthRayWithJacobian(s.ir_model, s.ir.data(), s.shift, c->rays.pixels[i].x(), s.v,
                                                                    &c->rays.ray[2 * i], &c->rays.jac[2 * c->rays.n_theta * i])));
  c->planes.plane.resize(1);
  c->planes.jac.resize(1);
  BoardPlaneWithJacobian(s.ir_left.q(), s.ir_left.t(), s.left_board.q(), s.left_board.t(), c->planes.plane[0].data(),
                         c->planes.jac[0].data());
}

std::vector<double*> Blocks(Scene* s, bool wall) {
  std::vector<double*> p = {s->ir.data(), s->shift, s->depth_params.data(), &s->d[0], &s->d[1], &s->d[2], &s->d[3]};
  if (wall) p.push_back(s->wall_m.data());
  else p.insert(p.end(), {s->ir_left.data(), s->left_board.data()});
  return p;
}

// Two rows (the scene's pixel and a neighbour 7 px to the right) with a Cauchy loss on the second:
// the block's rows, their own losses and the shared plane are all exercised.
DepthResidualBlock MakeBlock(const Caches& c, DepthEncoding enc, bool wall, double measured, const Scene& s,
                             const ceres::LossFunction* loss, const bool* apply, const double* inv_scale, DepthGauge* g) {
  g->encoding = enc;
  DepthBlockSetup setup;
  setup.rays = &c.rays;
  setup.planes = wall ? nullptr : &c.planes;
  setup.model = FindDepthModel("polynomial");
  setup.gauge = g;
  setup.inv_scale = inv_scale;
  setup.apply_loss = apply;
  setup.num_d = 4;
  std::vector<DepthRow> rows(2);
  for (int r = 0; r < 2; ++r) {
    rows[r].pixel = r;
    rows[r].measured = measured + 7 * r;
    rows[r].inv_sigma = 0.5;
    for (int k = 0; k < 4; ++k) rows[r].d_weight[k] = r == 0 ? s.d_weight[k] : s.d_weight[3 - k];
  }
  rows[1].loss = loss;
  return DepthResidualBlock(setup, rows, static_cast<int>(s.depth_params.size()));
}

// The block's rows at the scene's values (caches filled there); with jac_out, block `block`'s Jacobian.
std::vector<double> Evaluate(Scene* s, DepthEncoding enc, bool wall, double measured, double* jac_out = nullptr, int block = -1,
                             bool robust = true) {
  Caches c;
  Fill(*s, &c);
  const ceres::CauchyLoss loss(1.0);
  const double inv_scale = 1.0;
  DepthGauge g;
  const DepthResidualBlock r = MakeBlock(c, enc, wall, measured, *s, &loss, &robust, &inv_scale, &g);
  std::vector<double*> p = Blocks(s, wall);
  std::vector<double> res(2);
  std::vector<std::vector<double>> J(p.size());
  std::vector<double*> jp(p.size(), nullptr);
  for (size_t b = 0; b < p.size(); ++b) J[b].resize(2 * r.parameter_block_sizes()[b]), jp[b] = J[b].data();
  EXPECT_TRUE(r.Evaluate(p.data(), res.data(), jp.data()));
  if (jac_out) std::copy(J[block].begin(), J[block].end(), jac_out);
  return res;
}

void CheckJacobians(CameraModelType model, DepthEncoding enc, bool wall) {
  Scene s = MakeScene(model, enc);
  const double measured = enc == DepthEncoding::kDepthMm ? 1450.0 : 800.0;
  const std::vector<double*> p = Blocks(&s, wall);
  const std::vector<int> sizes = {static_cast<int>(s.ir.size()), 2, static_cast<int>(s.depth_params.size()), 1, 1, 1, 1};
  std::vector<int> all = sizes;
  if (wall) all.push_back(3);
  else all.push_back(7), all.push_back(7);
  for (size_t b = 0; b < p.size(); ++b) {
    std::vector<double> analytic(2 * all[b]);
    Evaluate(&s, enc, wall, measured, analytic.data(), static_cast<int>(b));
    for (int k = 0; k < all[b]; ++k) {
      const double x0 = p[b][k];
      // Steps of 1e-6 (relative for large values); a wall's m is about 5e-4, so relative there.
      const bool plane_m = wall && b + 1 == p.size();
      const double h = 1e-6 * (plane_m ? std::abs(x0) : std::max(std::abs(x0), 1.0));
      p[b][k] = x0 + h;
      const std::vector<double> plus = Evaluate(&s, enc, wall, measured);
      p[b][k] = x0 - h;
      const std::vector<double> minus = Evaluate(&s, enc, wall, measured);
      p[b][k] = x0;
      for (int r = 0; r < 2; ++r) {
        const double numeric = (plus[r] - minus[r]) / (2 * h);
        EXPECT_NEAR(analytic[r * all[b] + k], numeric, 2e-5 * std::max(1.0, std::abs(numeric)))
            << "row " << r << " block " << b << " coordinate " << k << (wall ? " wall" : " board") << " model " << CameraModelName(model);
      }
    }
  }
}

TEST(DepthResidual, JacobiansMatchCentralDifferencesPinholeBoard) { CheckJacobians(CameraModelType::kPinhole, DepthEncoding::kDepthMm, false); }
TEST(DepthResidual, JacobiansMatchCentralDifferencesPinholeWall) { CheckJacobians(CameraModelType::kPinhole, DepthEncoding::kDepthMm, true); }
TEST(DepthResidual, JacobiansMatchCentralDifferencesFisheyeBoard) { CheckJacobians(CameraModelType::kFisheye, DepthEncoding::kDepthMm, false); }
TEST(DepthResidual, JacobiansMatchCentralDifferencesDisparityWall) { CheckJacobians(CameraModelType::kPinhole, DepthEncoding::kKinectDisparity, true); }

// The value against the geometry written out: a distortion-free pinhole IR camera, depth pixel (u, v)
// sees IR pixel (u + 3.1, v - 0.4), whose ray (x, y, 1) meets the board plane n . p = nd at
// Z = nd / (n . (x, y, 1)); with no correction (D = 0) the sensor reports Z itself.
TEST(DepthResidual, ValueIsTheMeasurementAgainstThePlaneDepthAlongTheShiftedRay) {
  Scene s = MakeScene(CameraModelType::kPinhole, DepthEncoding::kDepthMm);
  s.ir = {570, 572, 320, 240, 0, 0, 0, 0, 0};
  for (double& d : s.d) d = 0.0;
  const double x = (s.u + 3.1 - 320) / 570.0, y = (s.v - 0.4 - 240) / 572.0;
  // The board plane in the ir frame from the two transforms: n = R_ir_left R_left_board e_z.
  const Eigen::Matrix4d T_ir_board = s.ir_left.ToMatrix() * s.left_board.ToMatrix();
  const Eigen::Vector3d n = T_ir_board.block<3, 1>(0, 2), o = T_ir_board.block<3, 1>(0, 3);
  const double z_board = n.dot(o) / n.dot(Eigen::Vector3d(x, y, 1));
  EXPECT_NEAR(Evaluate(&s, DepthEncoding::kDepthMm, false, 1500.0)[0], (1500.0 - z_board) * 0.5, 1e-9);
  const double z_wall = 1.0 / s.wall_m.dot(Eigen::Vector3d(x, y, 1));
  EXPECT_NEAR(Evaluate(&s, DepthEncoding::kDepthMm, true, 1500.0)[0], (1500.0 - z_wall) * 0.5, 1e-9);
  // The second row (pixel u + 7, measurement + 7 mm) carries a Cauchy loss of scale 1: its residual is
  // sign(r) sqrt(log(1 + r^2)), and without the loss the plain weighted residual.
  const double x1 = (s.u + 7 + 3.1 - 320) / 570.0;
  const double z1 = 1.0 / s.wall_m.dot(Eigen::Vector3d(x1, y, 1));
  const double r1 = (1507.0 - z1) * 0.5;
  EXPECT_NEAR(Evaluate(&s, DepthEncoding::kDepthMm, true, 1500.0)[1], (r1 < 0 ? -1 : 1) * std::sqrt(std::log1p(r1 * r1)), 1e-9);
  EXPECT_NEAR(Evaluate(&s, DepthEncoding::kDepthMm, true, 1500.0, nullptr, -1, false)[1], r1, 1e-9);
  // In disparity: the sensor reports d = (1000 / Z - c0) / c1 for the plane's Z.
  Scene sd = MakeScene(CameraModelType::kPinhole, DepthEncoding::kKinectDisparity);
  sd.ir = s.ir;
  for (double& d : sd.d) d = 0.0;
  const double d_wall = (1000.0 / z_wall - 3.1) / -0.0029;
  EXPECT_NEAR(Evaluate(&sd, DepthEncoding::kKinectDisparity, true, 800.0)[0], (800.0 - d_wall) * 0.5, 1e-7);
}

// A row whose pixel has no ray at this evaluation point (the cache says invalid) contributes 0 with a
// zero Jacobian, and the block still evaluates: the other row keeps its value and derivatives.
TEST(DepthResidual, RowWithoutARaySitsOut) {
  Scene s = MakeScene(CameraModelType::kPinhole, DepthEncoding::kDepthMm);
  for (bool wall : {false, true}) {
    Caches c;
    Fill(s, &c);
    const double inv_scale = 1.0;
    const bool robust = false;
    DepthGauge g;
    const DepthResidualBlock full = MakeBlock(c, DepthEncoding::kDepthMm, wall, 1500.0, s, nullptr, &robust, &inv_scale, &g);
    std::vector<double*> p = Blocks(&s, wall);
    auto evaluate = [&](const DepthResidualBlock& b, std::vector<double>* res, std::vector<std::vector<double>>* J) {
      res->assign(2, NAN);
      J->assign(p.size(), {});
      std::vector<double*> jp(p.size());
      for (size_t k = 0; k < p.size(); ++k) (*J)[k].assign(2 * b.parameter_block_sizes()[k], NAN), jp[k] = (*J)[k].data();
      return b.Evaluate(p.data(), res->data(), jp.data());
    };
    std::vector<double> r_full, r_out;
    std::vector<std::vector<double>> J_full, J_out;
    ASSERT_TRUE(evaluate(full, &r_full, &J_full));
    c.rays.valid[0] = 0;
    const DepthResidualBlock out = MakeBlock(c, DepthEncoding::kDepthMm, wall, 1500.0, s, nullptr, &robust, &inv_scale, &g);
    c.rays.too_many_invalid = true;  // a step that folded the model over many pixels: refused
    EXPECT_FALSE(evaluate(out, &r_out, &J_out));
    c.rays.too_many_invalid = false;
    ASSERT_TRUE(evaluate(out, &r_out, &J_out)) << "one pixel without a ray rejected the evaluation";
    EXPECT_EQ(r_out[0], 0.0);
    EXPECT_NE(r_full[0], 0.0);
    EXPECT_DOUBLE_EQ(r_out[1], r_full[1]);
    for (size_t k = 0; k < p.size(); ++k) {
      const int n = out.parameter_block_sizes()[k];
      for (int j = 0; j < n; ++j) {
        EXPECT_EQ(J_out[k][j], 0.0) << "block " << k << " column " << j;
        EXPECT_DOUBLE_EQ(J_out[k][n + j], J_full[k][n + j]) << "block " << k << " column " << j;
      }
    }
  }
}

}  // namespace
}  // namespace rigcal
