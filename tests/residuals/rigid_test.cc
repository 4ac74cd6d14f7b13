#include "residuals/rigid.h"

#include <gtest/gtest.h>

namespace rigcal {
namespace {

Eigen::Matrix4d SomeTransform() {
  return MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(0.1, -0.3, 0.2)), Eigen::Vector3d(-60.5, 2.0, 7.25));
}

TEST(Rigid, PoseBlocksRoundTripAndApply) {
  const Eigen::Matrix4d T = SomeTransform();
  const PoseBlocks b = PoseBlocks::FromMatrix(T);
  EXPECT_LT((b.ToMatrix() - T).cwiseAbs().maxCoeff(), 1e-12);
  const Eigen::Vector3d p(120, -40, 900);
  double out[3];
  TransformPointByPose(b.data(), p.data(), out);
  EXPECT_LT((Eigen::Vector3d(out[0], out[1], out[2]) - ApplyTransform(T, p)).norm(), 1e-9);
}

TEST(Rigid, InverseAndAngles) {
  const Eigen::Matrix4d T = SomeTransform();
  EXPECT_LT((T * InverseTransform(T) - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(RotationAngleDeg(T.topLeftCorner<3, 3>()), Eigen::Vector3d(0.1, -0.3, 0.2).norm() * 180 / M_PI, 1e-9);
  const Eigen::Matrix4d small = MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(0, 0, 1e-7)), Eigen::Vector3d::Zero());
  EXPECT_NEAR(RotationDifferenceDeg(Eigen::Matrix4d::Identity(), small), 1e-7 * 180 / M_PI, 1e-15);
  // roll/pitch/yaw reproduce the rotation Rz(yaw) Ry(pitch) Rx(roll)
  const Eigen::Vector3d rpy = RollPitchYawDeg(T.topLeftCorner<3, 3>()) * M_PI / 180;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX())).toRotationMatrix();
  EXPECT_LT((R - T.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Rigid, CheckRigidNamesTheProblem) {
  EXPECT_EQ(CheckRigid(SomeTransform()), "");
  Eigen::Matrix4d T = SomeTransform();
  T(0, 0) *= 1.1;
  EXPECT_NE(CheckRigid(T).find("orthonormal"), std::string::npos);
  T = SomeTransform();
  T.topLeftCorner<3, 3>() *= -1;
  EXPECT_NE(CheckRigid(T).find("reflection"), std::string::npos);
  T = SomeTransform();
  T(3, 1) = 0.5;
  EXPECT_NE(CheckRigid(T).find("last row"), std::string::npos);
  T = SomeTransform();
  T(1, 3) = NAN;
  EXPECT_NE(CheckRigid(T).find("non-finite"), std::string::npos);
}

}  // namespace
}  // namespace rigcal
