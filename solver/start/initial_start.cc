#include "solver/start/initial_start.h"

#include <glog/logging.h>

#include "io/error.h"
#include "io/rectification.h"
#include "solver/staged/rig_geometry.h"
#include "solver/start/fast_start.h"

namespace rigcal {
namespace {

// Each camera the calibration and the dataset share must be the dataset's camera.
void CheckCameras(const CalibrationInput& in, const RigCalibration& initial, const std::string& source) {
  if (!initial.Has("left")) throw Error(source, "has no left camera (the rig's frame)");
  for (const auto& [name, cam] : initial.cameras) {
    if (!in.HasCamera(name) || !in.image_sizes.count(name)) continue;
    const cv::Size size = in.image_sizes.at(name);
    if (cam.width != size.width || cam.height != size.height)
      throw Error(source, name + " is " + std::to_string(cam.width) + "x" + std::to_string(cam.height) + " px, the dataset's " + name +
                              " images are " + std::to_string(size.width) + "x" + std::to_string(size.height));
    if (cam.model != in.spec.cameras.at(name).model)
      throw Error(source, name + " is a " + CameraModelName(cam.model) + " camera, the dataset's is " +
                              CameraModelName(in.spec.cameras.at(name).model));
  }
}

// The board poses through the left camera, one PnP per view.
void BoardPoses(const CalibrationInput& in, const Camera& left, StagedResult* res) {
  res->T_left_board.clear();
  for (const CornerObservation& c : in.corners) {
    if (c.camera != "left") continue;
    Eigen::Matrix4d T;
    if (BoardPoseFromCorners(left, in.spec.board, c.points, &T))
      res->T_left_board[c.stem] = T;
    else
      res->log.push_back("initial start: no board pose for left " + c.stem + " (PnP failed); the frame's corners are not used");
  }
  if (res->T_left_board.empty()) throw Error("initial start: no board pose through the left camera in any frame");
}

// The calibration's depth model when it fits the dataset's depth; else left to the joint (provisional).
void DepthStart(const CalibrationInput& in, const RigCalibration& initial, const std::string& source, StagedResult* res) {
  res->calib.depth.reset();
  res->depth.reset();
  if (!in.spec.has_depth || !res->calib.Has("ir")) return;
  StagedDepth sd;
  if (initial.depth && initial.Has("ir")) {
    if (initial.depth->measurement.encoding != in.spec.depth.encoding)
      throw Error(source, std::string("its depth model is for ") + DepthEncodingName(initial.depth->measurement.encoding) +
                              " depth, the dataset's depth maps are " + DepthEncodingName(in.spec.depth.encoding));
    res->calib.depth = initial.depth;
    res->calib.depth->measurement = in.spec.depth;  // the dataset says what its raw values are
  } else {
    DepthCalibration depth;
    depth.measurement = in.spec.depth;
    depth.model = DefaultDepthModelName(depth.measurement.encoding);
    depth.params = depth.Model().Identity(depth.measurement.encoding);
    res->calib.depth = depth;
    sd.provisional = true;
    res->log.push_back("initial start: " + source + " has no depth model; it is estimated on the refined cameras");
  }
  res->depth = sd;
}

}  // namespace

StagedResult StartFromCalibration(const CalibrationInput& in, const RigCalibration& initial, const std::string& source,
                                  int threads) {
  CheckCameras(in, initial, source);
  std::vector<std::string> missing;
  for (const auto& [name, spec] : in.spec.cameras)
    if (!initial.Has(name)) missing.push_back(name);
  StagedResult res;
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
    LOG(INFO) << "initial start: " << source << " has no " << list << " camera; the fast start gives it";
    res = FastStart(in, threads);
    res.log.push_back("initial start: " + list + " from the fast start (" + source + " has no such camera)");
  }
  for (const auto& [name, cam] : initial.cameras) {
    if (!in.HasCamera(name)) {
      res.log.push_back("initial start: " + source + "'s " + name + " camera is not in the dataset; left out");
      continue;
    }
    res.calib.cameras[name] = cam;
  }
  if (initial.T_left_right && in.HasCamera("right")) res.calib.T_left_right = initial.T_left_right;
  if (initial.T_left_ir && in.HasCamera("ir")) res.calib.T_left_ir = initial.T_left_ir;
  BoardPoses(in, res.calib.cameras.at("left"), &res);
  res.rect.reset();
  if (res.calib.Has("right") && res.calib.T_left_right) res.rect = ComputeRectification(res.calib);
  DepthStart(in, initial, source, &res);
  res.calib.provenance = {{"method", "initial calibration " + source}, {"source", in.source}};
  if (const std::string p = res.calib.Validate(); !p.empty()) throw Error(source, "as a start for this dataset: " + p);
  return res;
}

}  // namespace rigcal
