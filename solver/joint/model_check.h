// The model-mismatch check (docs/joint.md, "Model check"): residual structure larger than the
// estimated noise explains. Residuals are pooled by image region (corners per camera, depth over the
// depth image) and by frame; a pool whose mean normalised residual lies more than `z_threshold`
// standard errors from zero, and is at least `min_mean` of the noise, is flagged with where it is.
// A held parameter that should be free, a too coarse D or a wrong camera model show up this way.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "solver/joint/joint_residuals.h"

namespace rigcal {

struct ModelCheckOptions {
  int regions_x = 8, regions_y = 6;
  double z_threshold = 5.0;  // standard errors of the pool's mean
  double min_mean = 0.1;     // of the noise sigma: smaller structure is not worth a flag
  double clip = 4.0;         // normalised residuals are clipped here before pooling (outliers)
};

struct ModelCheckFlag {
  std::string type;    // "left corners", "board depth", ...
  std::string where;   // "region u 0-80, v 160-240" or "frame 014"
  int count = 0;
  double mean = 0;     // mean residual in px or the depth unit (corners: the larger component)
  double z = 0;        // in standard errors
  std::string Describe(const std::string& unit) const;
};

struct ModelCheck {
  std::vector<ModelCheckFlag> flags;
  int pools = 0;  // how many pools were tested
  // Per pool type ("depth", "left corners (u)", ...): sqrt of the mean squared z of its pools when
  // that mean exceeds what independent noise gives (1 + 3 sqrt(2 / pools), a chi-square test), else 1.
  // Residuals whose pools scatter this much more than their standard errors carry that much less
  // information than independent ones: the covariance widens that type's sigmas by it (Birge's ratio;
  // docs/joint.md, "Model check").
  std::map<std::string, double> dispersion;
  // Per pool type: the RMS over the image's region pools of their mean residual beyond what their
  // noise gives, sqrt(mean(mean^2 - SE^2)) (0 when the noise explains them), in px or the depth unit:
  // the size of the structure, whatever the number of residuals (unlike the dispersion, which grows
  // with it). Frames' pools are not in it.
  std::map<std::string, double> structure;
  // The dispersion of a residual kind (corners: the larger of u and v; depth: "depth"); 1 when absent.
  double Dispersion(ResidualKind kind) const;
};

// One residual component as the check sees it.
struct CheckedResidual {
  std::string type;      // pools are per type: "left corners (u)", "depth", ...
  std::string frame;     // "frame 014", "wall w003"
  Eigen::Vector2d where; // pixel (in the camera's or the depth image)
  cv::Size image;        // the image `where` lies in (regions divide it)
  double normalised = 0; // in units of the estimated noise
  double physical = 0;   // in px or the depth unit
};

ModelCheck CheckResiduals(const std::vector<CheckedResidual>& residuals, const ModelCheckOptions& options = {});
// The joint problem's residuals as CheckedResiduals, then CheckResiduals.
ModelCheck CheckModel(const JointProblem& problem, const ResidualValues& values, const ModelCheckOptions& options = {});

}  // namespace rigcal
