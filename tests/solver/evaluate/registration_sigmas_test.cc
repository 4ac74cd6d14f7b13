// The calibration's sigma directions of what moves the sensor's registration
// (solver/evaluate/registration_sigmas.h) against a covariance set by hand.
#include "solver/evaluate/registration_sigmas.h"

#include <cmath>

#include <gtest/gtest.h>

#include "residuals/rigid.h"

namespace rigcal {
namespace {

// Diagonal sigmas: T_left_ir 1, 2, 3 mm and 0.1, 0.2, 0.3 deg, the shift 0.5 / 0.25 px, the ir camera's
// fx fy cx cy 1 / 2 / 0.5 / 0.25 px (its distortion held: 0), the herrera depth model's a1 c0 c1 in its
// solve parametrisation 1e-4 / 0.01 / 1e-5 (D_solve kept). The directions' squared moves sum to each
// variance; a parameter without a sigma (NaN) is named and left out, the others still carried.
TEST(RegistrationSigmas, DirectionsSpanTheCovariance) {
  RigCalibration c;
  c.cameras["left"] = Camera::Make(CameraModelType::kPinhole, 640, 480, 500, 500, 320, 240, {0, 0, 0, 0, 0});
  c.cameras["ir"] = c.cameras["left"];
  c.T_left_ir = MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(0.01, -0.02, 0.005)), Eigen::Vector3d(25, -3, 1));
  c.depth = DepthCalibration();
  c.depth->model = "herrera";
  c.depth->measurement.encoding = DepthEncoding::kKinectDisparity;
  c.depth->params = {3.1, -0.0029, 1.4, 0.0025};
  std::string note;
  EXPECT_TRUE(RegistrationSigmaDirections(c, &note).empty());
  EXPECT_FALSE(note.empty());
  c.uncertainty["T_left_ir"] = {{"tx", "ty", "tz", "rx", "ry", "rz"}, {1, 2, 3, 0.1, 0.2, 0.3}, true, ""};
  c.uncertainty["depth"] = {{"shift_u", "shift_v"}, {0.5, 0.25}, true, ""};
  c.uncertainty["ir"] = {{"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"}, {1, 2, 0.5, 0.25, 0, 0, 0, 0, 0}, true, ""};
  RegistrationSigmaDirections(c, &note);
  EXPECT_NE(note.find("depth_model.a1"), std::string::npos) << "a depth model without sigmas is named: " << note;
  c.uncertainty["depth_model"] = {{"a1", "c0", "c1"}, {1e-4, 0.01, 1e-5}, true, ""};
  const std::vector<RigCalibration> dirs = RegistrationSigmaDirections(c, &note);
  ASSERT_EQ(dirs.size(), 15u);
  EXPECT_TRUE(note.empty()) << note;
  const Eigen::Matrix4d T0 = InverseTransform(*c.T_left_ir);
  Eigen::Vector3d t2 = Eigen::Vector3d::Zero(), r2 = Eigen::Vector3d::Zero();
  double su2 = 0, sv2 = 0;
  Eigen::Vector4d k2 = Eigen::Vector4d::Zero();
  Eigen::Vector3d m2 = Eigen::Vector3d::Zero();
  // The solve parameters by hand (residuals/depth_model_herrera.h): a1, c0, c1, and D_solve's scale
  // k = exp(a0 - a1 d_ref), d_ref the disparity of 2 m, which a move must keep.
  const auto solve = [](const std::vector<double>& f, double* k) {
    const double d_ref = (1000.0 / 2000.0 - 3.1) / -0.0029;  // the gauge of the unmoved parameters
    *k = std::exp(f[2] - f[3] * d_ref);
    return Eigen::Vector3d(f[3], f[0], f[1]);
  };
  double k0 = 0;
  const Eigen::Vector3d s0 = solve(c.depth->params, &k0);
  for (const RigCalibration& d : dirs) {
    const Eigen::Matrix4d T = InverseTransform(*d.T_left_ir);
    const Eigen::Vector3d dt = T.block<3, 1>(0, 3) - T0.block<3, 1>(0, 3);
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(T.block<3, 3>(0, 0) * T0.block<3, 3>(0, 0).transpose()));
    const Eigen::Vector3d dr = aa.axis() * aa.angle() * 180 / M_PI;
    t2 += dt.cwiseAbs2(), r2 += dr.cwiseAbs2();
    su2 += std::pow(d.depth->shift_u_px - c.depth->shift_u_px, 2), sv2 += std::pow(d.depth->shift_v_px - c.depth->shift_v_px, 2);
    for (int i = 0; i < 4; ++i) k2[i] += std::pow(d.cameras.at("ir").params[i] - c.cameras.at("ir").params[i], 2);
    for (int i = 4; i < 9; ++i) EXPECT_EQ(d.cameras.at("ir").params[i], 0.0);  // held
    double k = 0;
    m2 += (solve(d.depth->params, &k) - s0).cwiseAbs2();
    EXPECT_NEAR(k, k0, 1e-9 * k0) << "D_solve kept";
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(std::sqrt(t2[k]), k + 1.0, 1e-9);
    EXPECT_NEAR(std::sqrt(r2[k]), 0.1 * (k + 1), 1e-6);
  }
  EXPECT_NEAR(std::sqrt(su2), 0.5, 1e-12);
  EXPECT_NEAR(std::sqrt(sv2), 0.25, 1e-12);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(std::sqrt(k2[i]), (Eigen::Vector4d(1, 2, 0.5, 0.25))[i], 1e-12) << i;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(std::sqrt(m2[i]), (Eigen::Vector3d(1e-4, 0.01, 1e-5))[i], 1e-9 * (Eigen::Vector3d(1e-4, 0.01, 1e-5))[i]) << i;
  c.uncertainty["T_left_ir"].stddev[2] = NAN;
  EXPECT_EQ(RegistrationSigmaDirections(c, &note).size(), 14u);
  EXPECT_NE(note.find("T_ir_left.tz"), std::string::npos) << note;
}

}  // namespace
}  // namespace rigcal
