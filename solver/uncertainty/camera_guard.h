// The camera guard of the joint's staged release (docs/joint.md, "Staged release and the camera
// guard"): each camera that has corners, and each transform between two such cameras, is first
// solved from its corners alone; depth rows that move one of them by more than a few of its
// corners-only sigmas are rows the depth model cannot explain (a wrong model, an unmodelled effect,
// colour and depth from different moments), and the joint must not hand that result out as if
// nothing happened.
#pragma once

#include <string>
#include <vector>

#include "residuals/rigid.h"
#include "solver/joint/joint_problem.h"

namespace rigcal {

// The corners-only solution and its marginal sigmas of every guarded parameter: every intrinsic of
// each camera with corners ("left.fx" ... "left.k3"), and T_right_left / T_ir_left (translation mm, rotation
// deg as the left perturbation from the reference) where both cameras have corners.
struct CameraReference {
  std::vector<std::string> names;
  std::vector<double> values, sigmas;
  PoseBlocks right_left, ir_left;  // the reference transforms (their rotation is the origin of the rotation entries)
  bool empty() const { return names.empty(); }
};

struct GuardMove {
  std::string name;
  double from = 0, to = 0;  // the reference's value and the one now (rotation: 0 and the angle moved)
  double sigma = 0;         // the reference's sigma
  double sigmas() const { return std::abs(to - from) / sigma; }
  std::string Describe() const;  // "left fx 483.10 px against 521.57 +- 2.04 px from the corners alone: 18.9 sigmas"
};

// At the corners problem's solution (a JointProblem without depth rows): its corner noise estimated
// from its own residuals, then the marginal covariance (robust losses as a sandwich). Parameters the
// corners leave undetermined are not guarded.
CameraReference CornerReference(JointProblem* corners, double corner_sigma_px, int threads);

// Every guarded parameter of `b` against the reference, the largest move first.
std::vector<GuardMove> GuardMoves(const JointBlocks& b, const CameraReference& ref);

}  // namespace rigcal
