#include "residuals/depth_model.h"

#include <algorithm>

#include "residuals/depth_model_impl.h"
#include "residuals/depth_model_herrera.h"
#include "residuals/depth_model_linear.h"
#include "residuals/depth_model_polynomial.h"

namespace rigcal {

const char* DepthEncodingName(DepthEncoding e) {
  return e == DepthEncoding::kDepthMm ? "depth_mm" : "kinect_disparity";
}

bool ParseDepthEncoding(const std::string& name, DepthEncoding* e) {
  if (name == "depth_mm") *e = DepthEncoding::kDepthMm;
  else if (name == "kinect_disparity") *e = DepthEncoding::kKinectDisparity;
  else return false;
  return true;
}

int DepthModel::NumFileParams(DepthEncoding e) const { return static_cast<int>(FileParamNames(e).size()); }

std::vector<std::string> DepthModel::FileParamNames(DepthEncoding e) const {
  std::vector<std::string> names;
  for (const auto& k : FileKeys(e)) names.insert(names.end(), k.names.begin(), k.names.end());
  return names;
}

namespace {

// The registry: one adapter per model struct. A new model is a new header plus one line here.
const std::vector<const DepthModel*>& Registry() {
  static const DepthModelAdapter<PolynomialDepthModel> polynomial;
  static const DepthModelAdapter<HerreraDepthModel> herrera;
  static const DepthModelAdapter<LinearDepthModel> linear;
  static const std::vector<const DepthModel*> models = {&polynomial, &herrera, &linear};
  return models;
}

}  // namespace

const DepthModel* FindDepthModel(const std::string& name) {
  for (const DepthModel* m : Registry())
    if (name == m->Name()) return m;
  return nullptr;
}

std::vector<std::string> DepthModelNames() {
  std::vector<std::string> names;
  for (const DepthModel* m : Registry()) names.push_back(m->Name());
  return names;
}

const char* DefaultDepthModelName(DepthEncoding e) {
  return e == DepthEncoding::kKinectDisparity ? "herrera" : "polynomial";
}

DepthCorrector::DepthCorrector(const DepthModel& model, DepthEncoding encoding, const std::vector<double>& params)
    : model_(&model) {
  gauge_ = model.MakeGauge(params, encoding);
  solve_.assign(model.NumSolveParams(encoding), 0.0);
  model.ToSolve(gauge_, params, solve_.data(), &k_);
}

std::vector<int> HeldWithoutPattern(const DepthModel& model, DepthEncoding e) {
  std::vector<int> held = model.ShapeParams(e);
  for (int i : model.AlwaysHeld(e)) held.push_back(i);
  std::sort(held.begin(), held.end());
  held.erase(std::unique(held.begin(), held.end()), held.end());
  return held;
}

}  // namespace rigcal
