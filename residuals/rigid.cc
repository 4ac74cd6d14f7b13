#include "residuals/rigid.h"

#include <cmath>
#include <sstream>

namespace rigcal {

PoseBlocks PoseBlocks::FromMatrix(const Eigen::Matrix4d& T) {
  PoseBlocks p;
  Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  p.v[0] = q.w();
  p.v[1] = q.x();
  p.v[2] = q.y();
  p.v[3] = q.z();
  for (int i = 0; i < 3; ++i) p.v[4 + i] = T(i, 3);
  return p;
}

Eigen::Matrix4d PoseBlocks::ToMatrix() const {
  Eigen::Quaterniond q(v[0], v[1], v[2], v[3]);
  q.normalize();
  return MakeTransform(q.toRotationMatrix(), Eigen::Vector3d(v[4], v[5], v[6]));
}

Eigen::Matrix4d MakeTransform(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = t;
  return T;
}

Eigen::Matrix4d InverseTransform(const Eigen::Matrix4d& T) {
  const Eigen::Matrix3d Rt = T.topLeftCorner<3, 3>().transpose();
  return MakeTransform(Rt, -Rt * T.topRightCorner<3, 1>());
}

Eigen::Vector3d ApplyTransform(const Eigen::Matrix4d& T, const Eigen::Vector3d& p) {
  return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
}

std::string CheckRigid(const Eigen::Matrix4d& T, double tol) {
  if (!T.allFinite()) return "transform has non-finite entries";
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > tol)
    return "rotation part is not orthonormal";
  if (R.determinant() < 0) return "rotation part is a reflection (determinant -1)";
  if (std::abs(T(3, 0)) + std::abs(T(3, 1)) + std::abs(T(3, 2)) > tol || std::abs(T(3, 3) - 1) > tol)
    return "last row is not [0 0 0 1]";
  return "";
}

double RotationAngleDeg(const Eigen::Matrix3d& R) {
  const double c = std::max(-1.0, std::min(1.0, (R.trace() - 1.0) / 2.0));
  // acos loses precision near 0; use the sine from the skew part there.
  const Eigen::Vector3d s(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * s.norm(), c) * 180.0 / M_PI;
}

double RotationDifferenceDeg(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  return RotationAngleDeg(A.topLeftCorner<3, 3>().transpose() * B.topLeftCorner<3, 3>());
}

Eigen::Vector3d RollPitchYawDeg(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::max(-1.0, std::min(1.0, -R(2, 0))));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Eigen::Vector3d(roll, pitch, yaw) * 180.0 / M_PI;
}

Eigen::Matrix3d RotationFromAxisAngle(const Eigen::Vector3d& axis_angle_rad) {
  const double angle = axis_angle_rad.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, axis_angle_rad / angle).toRotationMatrix();
}

}  // namespace rigcal
