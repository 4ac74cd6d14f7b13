// Rigid transforms. T_a_b maps a point in frame b into frame a: p_a = R p_b + t (CONTRACT.md).
// In Ceres problems a transform is two blocks: a quaternion [w, x, y, z] (ceres::QuaternionManifold)
// and a translation in millimetres; TransformPoint applies them to a point, templated for Jets.
#pragma once

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/rotation.h>

namespace rigcal {

// out = R(q) p + t, with q = [w, x, y, z] of unit norm.
template <typename T>
void TransformPoint(const T* q_wxyz, const T* t, const T* p, T* out) {
  ceres::UnitQuaternionRotatePoint(q_wxyz, p, out);
  out[0] += t[0];
  out[1] += t[1];
  out[2] += t[2];
}

// A transform as one parameter block of a Ceres problem: [w, x, y, z] of the rotation, then the
// translation in mm (ceres::ProductManifold of a QuaternionManifold and EuclideanManifold<3>; its
// tangent is [half the rotation vector of the left perturbation, translation]).
struct PoseBlocks {
  static constexpr int kSize = 7;
  double v[kSize] = {1, 0, 0, 0, 0, 0, 0};

  double* data() { return v; }
  const double* data() const { return v; }
  double* q() { return v; }
  const double* q() const { return v; }
  double* t() { return v + 4; }
  const double* t() const { return v + 4; }

  static PoseBlocks FromMatrix(const Eigen::Matrix4d& T);
  Eigen::Matrix4d ToMatrix() const;
};

// p_a = R p_b + t for a pose block [q, t].
template <typename T>
void TransformPointByPose(const T* pose, const T* p, T* out) {
  TransformPoint(pose, pose + 4, p, out);
}

Eigen::Matrix4d MakeTransform(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);
Eigen::Matrix4d InverseTransform(const Eigen::Matrix4d& T);
Eigen::Vector3d ApplyTransform(const Eigen::Matrix4d& T, const Eigen::Vector3d& p);

// Empty when T is a rigid transform (orthonormal rotation with det +1, last row 0 0 0 1, finite)
// within `tol`, else what is wrong with it.
std::string CheckRigid(const Eigen::Matrix4d& T, double tol = 1e-6);

// Angle of the rotation R in degrees (0..180).
double RotationAngleDeg(const Eigen::Matrix3d& R);
// Angle in degrees of the rotation that takes A's rotation to B's.
double RotationDifferenceDeg(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B);
// Roll, pitch, yaw in degrees with R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Vector3d RollPitchYawDeg(const Eigen::Matrix3d& R);
// Rotation from an axis-angle vector in radians (direction = axis, norm = angle).
Eigen::Matrix3d RotationFromAxisAngle(const Eigen::Vector3d& axis_angle_rad);

}  // namespace rigcal
