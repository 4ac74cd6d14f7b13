// The per-pixel detail of D (JointOptions::d_cell_px = 1, docs/joint.md "Per-pixel D"): estimated
// between the solves, not in them. Inside a solve it is a fixed term of each depth row; at the start
// and after each solve each pixel's detail takes one Gauss-Newton step on its own wall rows (robustly
// weighted), is shrunk by the pattern's size against its noise (empirical Bayes), and loses whatever
// the 16 px grid can carry (its weighted least-squares bilinear part), so that the detail holds only
// what the grid cannot. A pattern below its own noise is not estimated (the detail stays 0). A
// solved-for detail traded with the geometry: its mean and slopes are a depth bias no wall can see,
// and from the truth on nearly noise-free data ir fx came out 1.5 px off.
#pragma once

#include "solver/joint/joint_problem.h"

namespace rigcal {

struct DetailUpdate {
  int pixels = 0;           // pixels with wall rows (their detail is estimated, or 0 when not kept)
  double rms = 0;           // of the detail after the update (solve units: mm of f(Z_ref) D)
  double rms_change = 0;    // of the update
  double shrink = 0;        // typical share of a pixel's own estimate given up to the prior (0..1)
  bool kept = true;         // false: the pattern is below its noise (shrink > 0.5); the detail is 0
};

// No-op (pixels = 0) without a detail, without a pattern, or with D held.
DetailUpdate UpdateDetail(JointProblem* problem);

}  // namespace rigcal
