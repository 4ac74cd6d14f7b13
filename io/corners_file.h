// corners.yaml (CONTRACT.md): corner observations per camera and stem, with optional board corner
// ids. Detection writes it; simulated observation-level data and outside measurements come as it.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "residuals/board.h"

namespace rigcal {

struct CornerObservation {
  std::string camera;  // "left", "right" or "ir"
  std::string stem;
  std::vector<int> ids;                  // board corner index i + j * cols of each point
  std::vector<Eigen::Vector2d> points;   // pixels, OpenCV convention

  bool Complete(const BoardSpec& board) const { return static_cast<int>(ids.size()) == board.NumCorners(); }
};

// Reads corners.yaml. Observations that are malformed (unknown camera, ids out of range or repeated,
// wrong point count, non-finite values) are skipped with a message in `problems` naming the file,
// camera and stem; a file that cannot be parsed at all throws rigcal::Error.
std::vector<CornerObservation> ReadCorners(const std::string& path, const BoardSpec& board,
                                           const std::vector<std::string>& cameras,
                                           std::vector<std::string>* problems);
// Writes corners.yaml atomically; ids are written only for partial observations.
void WriteCorners(const std::string& path, const BoardSpec& board, const std::vector<CornerObservation>& obs);

}  // namespace rigcal
