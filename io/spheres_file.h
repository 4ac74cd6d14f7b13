// spheres.yaml (docs/spheres.md; a dataset whose dataset.yaml declares `sphere: { radius_mm: R }`):
// the outline points a camera saw of the ball in one frame. The simulator writes it at observation
// level; the ball's depth is the frame's map in depth/, and a stem listed here is a sphere frame.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace rigcal {

struct SphereObservation {
  std::string camera;  // "left", "right" or "ir"
  std::string stem;
  std::vector<Eigen::Vector2d> points;  // outline pixels, OpenCV convention
};

// Reads spheres.yaml: `observations: [ { camera, stem, points: N x 2 matrix } ]`. Malformed
// observations (camera not in the rig, no stem, not N x 2 with N >= 5, non-finite, a second one of
// the same camera and stem) are skipped with a message in `problems` naming the file; a file that
// cannot be parsed throws rigcal::Error.
std::vector<SphereObservation> ReadSpheres(const std::string& path, const std::vector<std::string>& cameras,
                                           std::vector<std::string>* problems);
// Writes spheres.yaml atomically.
void WriteSpheres(const std::string& path, const std::vector<SphereObservation>& obs);

}  // namespace rigcal
