// The depth sensor's model (docs/conventions.md, "Depth"): the IR ray a depth pixel sees, how a raw
// map value becomes a measurement, and the depth model that turns a measurement into a corrected Z
// in mm. Each model is one DepthModel (the interface below) in its own residuals/depth_model_*.h,
// registered by name in residuals/depth_model.cc; the joint problem, the staged depth step,
// correct-depth, register, compare and the simulator all reach the models through this interface.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "residuals/camera_models.h"

namespace rigcal {

enum class DepthEncoding { kDepthMm, kKinectDisparity };
const char* DepthEncodingName(DepthEncoding e);  // "depth_mm", "kinect_disparity"
bool ParseDepthEncoding(const std::string& name, DepthEncoding* e);

// Raw map value -> measurement: depth_mm gives Z = raw * unit_mm (mm); kinect_disparity gives the
// raw disparity d itself (disparity units). `invalid` marks "no measurement" (0 never is one in depth_mm).
struct DepthMeasurement {
  DepthEncoding encoding = DepthEncoding::kDepthMm;
  double unit_mm = 1.0;
  int invalid = 0;

  bool IsMeasurement(int raw) const {
    return raw != invalid && !(encoding == DepthEncoding::kDepthMm && raw == 0);
  }
  double Value(double raw) const { return encoding == DepthEncoding::kDepthMm ? raw * unit_mm : raw; }
  double Raw(double value) const { return encoding == DepthEncoding::kDepthMm ? value / unit_mm : value; }
  // The measurement's unit, for messages and reports: "mm" or "disparity".
  const char* Unit() const { return encoding == DepthEncoding::kDepthMm ? "mm" : "disparity"; }
};

// Kinect v1's disparity to depth: Z [m] = 1 / (c1 d + c0), here in mm.
template <typename T>
T DisparityToMm(const T& d, const T& c0, const T& c1) {
  return T(1000.0) / (c1 * d + c0);
}
template <typename T>
T MmToDisparity(const T& z_mm, const T& c0, const T& c1) {
  return (T(1000.0) / z_mm - c0) / c1;
}

// The fixed constants of a model's solve parametrisation (its gauge, docs/joint.md), chosen once per
// calibration from its starting values.
struct DepthGauge {
  DepthEncoding encoding = DepthEncoding::kDepthMm;
  double z_ref_mm = 2000.0;  // polynomial: f(z_ref) is held at 1 during the solve
  double d_ref = 0.0;        // herrera: the spatial term is exp(-a1 (d - d_ref)) during the solve
};

// A group of file parameters: its key in the calibration file's depth block, and its values' names.
struct DepthParamKey {
  std::string key;
  std::vector<std::string> names;  // one per value; a group of one value is written as a number
};

class DepthModel {
 public:
  virtual ~DepthModel() = default;
  virtual const char* Name() const = 0;
  // Whether the model uses the per-pixel pattern D(u, v) (the calibration file's distortion_map).
  virtual bool HasPattern() const = 0;
  virtual bool Supports(DepthEncoding e) const = 0;

  // The file block: parameter groups in order; `params` of a DepthCalibration is their values in
  // this order. Identity(): parameters that correct nothing (c0, c1 at Kinect v1's usual values).
  virtual std::vector<DepthParamKey> FileKeys(DepthEncoding e) const = 0;
  virtual std::vector<double> Identity(DepthEncoding e) const = 0;
  int NumFileParams(DepthEncoding e) const;
  std::vector<std::string> FileParamNames(DepthEncoding e) const;

  // The solve parametrisation, in which the scale shared by the parameters and D is fixed: D_solve =
  // k D_file with k from ToSolve, so that D_solve has the measurement's unit at the gauge's reference.
  virtual std::vector<std::string> SolveParamNames(DepthEncoding e) const = 0;
  int NumSolveParams(DepthEncoding e) const { return static_cast<int>(SolveParamNames(e).size()); }
  virtual DepthGauge MakeGauge(const std::vector<double>& file, DepthEncoding e) const = 0;
  virtual void ToSolve(const DepthGauge& g, const std::vector<double>& file, double* solve, double* k) const = 0;
  // File parameters for D_file = D_solve / k (the caller picks k, e.g. to give D_file RMS 1); k != 0,
  // and k > 0 unless AllowsNegativeScale() (a model whose pattern enters through exp() cannot flip it).
  virtual std::vector<double> FromSolve(const DepthGauge& g, const double* solve, double k) const = 0;
  virtual bool AllowsNegativeScale() const = 0;
  // Solve parameters the data never determine for this encoding (held in every solve).
  virtual std::vector<int> AlwaysHeld(DepthEncoding e) const = 0;
  // Solve parameters that shape how the pattern's effect changes with distance (polynomial: w0, w1):
  // the data determine them only when depth spans distances; 0 is their neutral value.
  virtual std::vector<int> ShapeParams(DepthEncoding e) const = 0;

  // In the solve parametrisation: measurement -> corrected Z (mm), and the inverse, the measurement
  // the sensor reports for a true Z, with its derivatives (any output pointer may be null; dm_dsolve
  // has NumSolveParams values). Both return false where there is no answer (Z <= 0, no root).
  virtual bool Corrected(const DepthGauge& g, const double* solve, double d, double m, double* z_mm) const = 0;
  virtual bool Measured(const DepthGauge& g, const double* solve, double d, double z_mm, double* m, double* dm_dz,
                        double* dm_dd, double* dm_dsolve) const = 0;
};

// The solve parameters that do nothing while D is zero (what shapes D's effect, ShapeParams) and those
// the model always holds, sorted: what a solve without a pattern (a ball per frame) holds.
std::vector<int> HeldWithoutPattern(const DepthModel& model, DepthEncoding e);

// The registered models ("polynomial", "herrera", "linear"); nullptr for an unknown name.
const DepthModel* FindDepthModel(const std::string& name);
std::vector<std::string> DepthModelNames();
// The model a calibration uses unless told otherwise: herrera on Kinect disparity, polynomial on mm.
const char* DefaultDepthModelName(DepthEncoding e);

// A model with its file parameters and pattern, evaluated per pixel outside the solve (simulator,
// correct-depth, register, compare, the staged steps): the solve form with k folded into D.
class DepthCorrector {
 public:
  // `pattern(u, v)` is D_file at a pixel; `params` the model's file parameters.
  DepthCorrector(const DepthModel& model, DepthEncoding encoding, const std::vector<double>& params);
  // Corrected Z (mm) of measurement m at a pixel whose D_file is d; false where there is none.
  bool Corrected(double d, double m, double* z_mm) const { return model_->Corrected(gauge_, solve_.data(), k_ * d, m, z_mm); }
  // The measurement the sensor reports for true Z at a pixel whose D_file is d.
  bool Measured(double d, double z_mm, double* m) const {
    return model_->Measured(gauge_, solve_.data(), k_ * d, z_mm, m, nullptr, nullptr, nullptr);
  }
  const DepthModel& model() const { return *model_; }

 private:
  const DepthModel* model_;
  DepthGauge gauge_;
  std::vector<double> solve_;
  double k_ = 0.0;
};

// Ray (z = 1) in the ir frame seen by depth pixel (u, v): the IR model's ray of pixel
// (u + shift_u, v + shift_v) (CONTRACT.md). `ir_params` is in the layout of IrModel.
template <typename IrModel, typename T>
bool DepthPixelRay(const T* ir_params, const T* shift_uv, const T& u, const T& v, T* ray) {
  const T pixel[2] = {u + shift_uv[0], v + shift_uv[1]};
  return IrModel::Unproject(ir_params, pixel, ray);
}

}  // namespace rigcal
