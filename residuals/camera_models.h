// The two camera models of the rig, written once and templated on the scalar so that Ceres
// functors (with ceres::Jet), the simulator, the OpenCV comparison and depth registration share them.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <ceres/jet.h>

namespace rigcal {

enum class CameraModelType { kFisheye, kPinhole };

// Name as written in dataset.yaml and calibration files ("fisheye", "pinhole").
const char* CameraModelName(CameraModelType type);
// Returns false when the name is not a known model.
bool ParseCameraModel(const std::string& name, CameraModelType* type);
// Number of intrinsic parameters of a model (see the layouts below).
int NumIntrinsics(CameraModelType type);
int NumDistortion(CameraModelType type);
// Names of a model's parameters in its layout: fx fy cx cy, then k1 k2 k3 k4 (fisheye) or k1 k2 p1 p2 k3.
std::vector<std::string> IntrinsicNames(CameraModelType type);

// OpenCV's cv::fisheye model (Kannala-Brandt), skew fixed at zero.
// Parameter layout: [fx, fy, cx, cy, k1, k2, k3, k4].
// theta = angle of the ray to the optical axis, theta_d = theta (1 + k1 t^2 + k2 t^4 + k3 t^6 + k4 t^8),
// pixel = (fx theta_d x / r + cx, fy theta_d y / r + cy) with r = |(x, y)|.
// Only rays with z > 0 exist in this model (theta < 90 degrees), as in OpenCV which divides by z.
struct FisheyeModel {
  static constexpr int kNumParams = 8;
  static constexpr int kNumDistortion = 4;
  static constexpr CameraModelType kType = CameraModelType::kFisheye;

  template <typename T>
  static T DistortTheta(const T* params, const T& theta) {
    const T t2 = theta * theta;
    return theta * (T(1) + t2 * (params[4] + t2 * (params[5] + t2 * (params[6] + t2 * params[7]))));
  }

  // Projects a point in the camera frame. Returns false for points with z <= 0.
  template <typename T>
  static bool Project(const T* params, const T* point, T* pixel) {
    using std::atan2;
    using std::sqrt;
    const T& x = point[0];
    const T& y = point[1];
    const T& z = point[2];
    if (!(z > T(0))) return false;
    const T r2 = x * x + y * y;
    T xd, yd;
    // Near the axis theta_d / r tends to 1 / z; the branch keeps derivatives finite there.
    if (r2 < T(1e-24) * z * z) {
      xd = x / z;
      yd = y / z;
    } else {
      const T r = sqrt(r2);
      const T theta = atan2(r, z);
      const T scale = DistortTheta(params, theta) / r;
      xd = scale * x;
      yd = scale * y;
    }
    pixel[0] = params[0] * xd + params[2];
    pixel[1] = params[1] * yd + params[3];
    return true;
  }

  // Ray of a pixel, returned with z = 1 (normalised image coordinates). Returns false where the
  // pixel lies beyond 90 degrees or where theta_d(theta) stops being monotonic (no unique ray).
  template <typename T>
  static bool Unproject(const T* params, const T* pixel, T* ray) {
    using std::abs;
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T xd = (pixel[0] - params[2]) / params[0];
    const T yd = (pixel[1] - params[3]) / params[1];
    const T rd2 = xd * xd + yd * yd;
    if (rd2 < T(1e-24)) {
      ray[0] = xd;
      ray[1] = yd;
      ray[2] = T(1);
      return true;
    }
    const T theta_d = sqrt(rd2);
    // Newton on g(theta) = DistortTheta(theta) - theta_d. Iterating with Jets converges the
    // derivative too (implicit function theorem), so this is usable inside Ceres functors.
    T theta = theta_d < T(1.5) ? theta_d : T(1.5);
    bool converged = false;
    for (int it = 0; it < 30; ++it) {
      const T t2 = theta * theta;
      const T g = DistortTheta(params, theta) - theta_d;
      const T dg = T(1) + t2 * (T(3) * params[4] +
                                t2 * (T(5) * params[5] + t2 * (T(7) * params[6] + t2 * T(9) * params[7])));
      if (!(dg > T(0))) return false;
      const T step = g / dg;
      theta -= step;
      if (theta < T(0)) theta = T(0);
      if (abs(step) < T(1e-14)) {
        converged = true;
        // One more step so that Jet derivatives are converged as well as the value.
        const T t2b = theta * theta;
        const T gb = DistortTheta(params, theta) - theta_d;
        const T dgb = T(1) + t2b * (T(3) * params[4] +
                                    t2b * (T(5) * params[5] + t2b * (T(7) * params[6] + t2b * T(9) * params[7])));
        theta -= gb / dgb;
        break;
      }
    }
    if (!converged || !(theta < T(M_PI / 2 - 1e-9))) return false;
    const T scale = sin(theta) / (cos(theta) * theta_d);  // tan(theta) / theta_d
    ray[0] = scale * xd;
    ray[1] = scale * yd;
    ray[2] = T(1);
    return true;
  }
};

// OpenCV's pinhole model with five distortion coefficients.
// Parameter layout: [fx, fy, cx, cy, k1, k2, p1, p2, k3] (OpenCV's order k1, k2, p1, p2, k3).
struct PinholeModel {
  static constexpr int kNumParams = 9;
  static constexpr int kNumDistortion = 5;
  static constexpr CameraModelType kType = CameraModelType::kPinhole;

  // Distorts normalised coordinates (x, y); optionally returns the 2x2 Jacobian (row major).
  template <typename T>
  static void Distort(const T* params, const T& x, const T& y, T* xd, T* yd, T* jac = nullptr) {
    const T& k1 = params[4];
    const T& k2 = params[5];
    const T& p1 = params[6];
    const T& p2 = params[7];
    const T& k3 = params[8];
    const T r2 = x * x + y * y;
    const T radial = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
    *xd = x * radial + T(2) * p1 * x * y + p2 * (r2 + T(2) * x * x);
    *yd = y * radial + p1 * (r2 + T(2) * y * y) + T(2) * p2 * x * y;
    if (jac != nullptr) {
      const T dradial_dr2 = k1 + r2 * (T(2) * k2 + T(3) * r2 * k3);
      jac[0] = radial + T(2) * x * x * dradial_dr2 + T(2) * p1 * y + T(6) * p2 * x;
      jac[1] = T(2) * x * y * dradial_dr2 + T(2) * p1 * x + T(2) * p2 * y;
      jac[2] = T(2) * x * y * dradial_dr2 + T(2) * p1 * x + T(2) * p2 * y;
      jac[3] = radial + T(2) * y * y * dradial_dr2 + T(6) * p1 * y + T(2) * p2 * x;
    }
  }

  // Projects a point in the camera frame. Returns false for points with z <= 0.
  template <typename T>
  static bool Project(const T* params, const T* point, T* pixel) {
    if (!(point[2] > T(0))) return false;
    const T x = point[0] / point[2];
    const T y = point[1] / point[2];
    T xd, yd;
    Distort(params, x, y, &xd, &yd);
    pixel[0] = params[0] * xd + params[2];
    pixel[1] = params[1] * yd + params[3];
    return true;
  }

  // Ray of a pixel with z = 1. Newton on the distortion (started at the distorted point); returns
  // false where it does not converge or the distortion's Jacobian is singular or folds over.
  template <typename T>
  static bool Unproject(const T* params, const T* pixel, T* ray) {
    using std::abs;
    const T xd = (pixel[0] - params[2]) / params[0];
    const T yd = (pixel[1] - params[3]) / params[1];
    T x = xd, y = yd;
    bool converged = false;
    for (int it = 0; it < 50; ++it) {
      T fx, fy, J[4];
      Distort(params, x, y, &fx, &fy, J);
      const T ex = fx - xd;
      const T ey = fy - yd;
      const T det = J[0] * J[3] - J[1] * J[2];
      if (!(det > T(1e-12))) return false;
      const T dx = (J[3] * ex - J[1] * ey) / det;
      const T dy = (-J[2] * ex + J[0] * ey) / det;
      x -= dx;
      y -= dy;
      if (abs(dx) + abs(dy) < T(1e-14)) {
        converged = true;
        Distort(params, x, y, &fx, &fy, J);  // one more step for converged Jet derivatives
        const T det2 = J[0] * J[3] - J[1] * J[2];
        const T ex2 = fx - xd;
        const T ey2 = fy - yd;
        x -= (J[3] * ex2 - J[1] * ey2) / det2;
        y -= (-J[2] * ex2 + J[0] * ey2) / det2;
        break;
      }
    }
    if (!converged) return false;
    ray[0] = x;
    ray[1] = y;
    ray[2] = T(1);
    return true;
  }
};

// Calls f(Model{}) with the model struct that `type` names, so that runtime code reaches the
// templated models without a switch in every caller.
template <typename F>
auto DispatchModel(CameraModelType type, F&& f) {
  if (type == CameraModelType::kFisheye) return f(FisheyeModel{});
  return f(PinholeModel{});
}

}  // namespace rigcal
