// A depth sensor without IR images (docs/conventions.md, "Depth-only sensors"): the depth camera's
// starting intrinsics from dataset.yaml's `cameras.ir.camera_matrix` (else a plausible default, named
// in the log) and the colour-to-depth transform in closed form from plane correspondences: each board
// frame's plane from the left corners against a plane fitted to its depth map, rotation from the
// normals (Kabsch), translation from the planes' distances. The joint refinement goes on from there.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "residuals/geometry.h"

namespace rigcal {

// An ir camera in the rig with depth but no corners of its own.
bool IsDepthOnly(const CalibrationInput& in);

// The depth camera to start from: the dataset's camera_matrix, else f = 0.9 x width at the centre
// (a Kinect v1 has 580-587 px at 640; a Structure Sensor about 570), without distortion.
Camera StartingDepthCamera(const CalibrationInput& in, std::vector<std::string>* log);


// The plane of the depth pixels under `mask` (raw map -> mm with `depth` without its pattern, rays
// through `ir` and depth's shift), least squares along the rays, refitted once without the points
// beyond 3 robust sigmas (residuals/geometry.h's FitPlaneAlongRays both times). points == 0 when fewer
// than 100 pixels remain.
Plane FitDepthPlane(const cv::Mat1w& raw, const Camera& ir, const DepthCalibration& depth, const cv::Mat1b& mask);

// The depth pixels of a board frame: the inner corners' quadrilateral shrunk to `shrink` about its
// centre, through T_ir_board and the ir camera (depth pixel = ir pixel - shift). Empty when any corner
// does not project.
cv::Mat1b BoardMask(const BoardSpec& board, const Camera& ir, const Eigen::Matrix4d& T_ir_board, double shrink,
                    double shift_u_px, double shift_v_px);

// Kinect's c0, c1 (Z [m] = 1 / (c1 d + c0)) by least squares over the board pixels of the frames, Z
// from the board plane (left corners through T_left_ir) along each depth pixel's ray; refitted once
// without the pixels beyond 3 robust sigmas. Returns the pixels used (0: too few, c0 c1 untouched).
int FitDisparityConstants(const CalibrationInput& in, const Camera& ir, const Eigen::Matrix4d& T_left_ir, double shift_u_px,
                          double shift_v_px, const std::map<std::string, Eigen::Matrix4d>& T_left_board, double* c0, double* c1);

// T_left_ir from planes seen by both: planes_left[i] and planes_ir[i] are the same board. Throws when
// the normals do not span 3 directions (boards all facing the same way).
Eigen::Matrix4d LeftFromIrByPlanes(const std::vector<Plane>& planes_left, const std::vector<Plane>& planes_ir);

// The largest set of plane pairs that one transform explains (within angle_deg between R n_left and
// n_ir, and dist_mm in distance): every triple of pairs whose normals span space proposes the
// transform, the one that explains most pairs wins (ties: the smaller residual sum). Indices in
// order; all of them when fewer than 4 pairs. A plane fitted to board and background together (a
// first mask that misses an oblique board) is no such pair: 7 of 26 were on a kinect-v1 run.
std::vector<int> ConsistentPlanes(const std::vector<Plane>& planes_left, const std::vector<Plane>& planes_ir, double angle_deg,
                                  double dist_mm);

// The stems of plane pairs ordered by how far T_left_ir leaves them apart, worst first: the larger of
// the distance along the depth plane's normal over 10 mm and the angle between the normals over 1 deg
// (the start's floors below). Ties keep the input order.
std::vector<std::string> RankByPlaneMisfit(const std::vector<Plane>& planes_left, const std::vector<Plane>& planes_ir,
                                           const std::vector<std::string>& stems, const Eigen::Matrix4d& T_left_ir);

// Both steps over the board frames with a left pose and a depth map, twice (the second with the
// board masks from the first transform). Fills calib->cameras["ir"] and calib->T_left_ir,
// `disagreeing` (when given) with the board frames whose depth plane the second pass left out (no
// common transform with the others, or off it by more than 3 robust sigmas and 10 mm or 1 deg: a
// board that moved between the colour image and the depth map), and `worst_first` (when given) with
// every board frame of the second pass, RankByPlaneMisfit at the final transform.
void DepthOnlyStart(const CalibrationInput& in, const std::map<std::string, Eigen::Matrix4d>& T_left_board,
                    RigCalibration* calib, std::vector<std::string>* log, std::vector<std::string>* disagreeing = nullptr,
                    std::vector<std::string>* worst_first = nullptr);

}  // namespace rigcal
