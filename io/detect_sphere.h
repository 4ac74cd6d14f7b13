// The ball's outline in an image (issue 28, docs/spheres.md): edges (Canny after a light blur), the
// closed contour whose ellipse fits best among those of a plausible size, and its points refined to
// the grey-level gradient's peak across the outline (sub-pixel). The points are kept as points: a
// fisheye lens does not image a ball as an ellipse; the ellipse only chooses the contour.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace rigcal {

struct BallOutline {
  std::string problem;                  // empty when found
  std::vector<Eigen::Vector2d> points;  // outline pixels, OpenCV convention
  double ellipse_rms_px = 0.0;          // the points against their ellipse
};

// `grey`: 8- or 16-bit single channel. Contours of fewer than `min_points` points or whose ellipse
// fits worse than `max_rms_px` are not balls.
BallOutline DetectBall(const cv::Mat& grey, int min_points = 40, double max_rms_px = 1.5);

}  // namespace rigcal
