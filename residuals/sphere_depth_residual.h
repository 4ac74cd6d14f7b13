// A ball's depth pixel in the sensor's own measurement (issue 28, docs/spheres.md, "Raw disparity"):
// the measurement against what the depth model predicts where the pixel's ray meets the ball,
//
//   r = (m_measured - M(Z_ball(ray), D = 0, model)) / sigma,
//
// with the ray through the depth camera's pinhole model, distortion included (its Newton unprojection
// with Jets), and M the depth model's prediction (residuals/depth_model.h). The
// same space as the board rows (docs/joint.md, "Depth residuals live in measurement space"): a Kinect's
// disparity noise is the same at every distance, its noise in mm grows as Z^2.
#pragma once

#include <vector>

#include <ceres/cost_function.h>
#include <Eigen/Core>

#include "residuals/depth_model.h"

namespace rigcal {

struct BallPixel {
  double u = 0, v = 0;   // depth pixel
  double measured = 0;   // the raw value as a measurement (mm or disparity units)
};

// Parameter blocks: the depth camera's pinhole intrinsics (9: fx fy cx cy k1 k2 p1 p2 k3), dr (3)
// and t (3) of T_ir_left = [exp(dr) R0 | t], the ball's centre in the left frame (3), the depth
// model's solve parameters (its NumSolveParams). For a centre already in the depth camera's frame,
// R0 = I with dr and t held at zero.
class BallMeasurementCost : public ceres::CostFunction {
 public:
  BallMeasurementCost(const BallPixel& p, double radius_mm, double sigma, const Eigen::Matrix3d& R0, const DepthModel& model,
                      const DepthGauge& gauge);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  BallPixel p_;
  double radius_, sigma_;
  Eigen::Matrix3d R0_;
  const DepthModel* model_;
  DepthGauge gauge_;
  int n_model_;
};

}  // namespace rigcal
