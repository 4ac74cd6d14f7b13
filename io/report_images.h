// Pictures of a calibration a person would rather look at than read: D as a colour map, corner
// residual vectors over each camera's image, per-frame residual bars. PNG via OpenCV, written atomically.
#pragma once

#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace rigcal {

// D (or any map) in a colour scale with its range written on it.
void WriteMapImage(const std::string& path, const cv::Mat1f& map, const std::string& title);
// Maps side by side on one colour scale from 0 to the largest value (NaN black), each titled and
// scaled to 640 px wide (full-size maps or sampled grids alike).
void WriteMapPanels(const std::string& path, const std::vector<cv::Mat1f>& maps, const std::vector<std::string>& titles,
                    const std::string& title);
// Residual vectors (scaled so that the 99th percentile is 20 px long) at the observed pixels.
void WriteResidualVectors(const std::string& path, cv::Size image_size,
                          const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& residuals,
                          const std::string& title);
// One bar per frame and residual type: RMS per frame (units given per type).
// Frames left out of a residual type (type -> stems) are drawn red at full height.
void WriteFrameBars(const std::string& path, const std::map<std::string, std::map<std::string, double>>& frame_rms,
                    const std::map<std::string, std::set<std::string>>& left_out = {});

}  // namespace rigcal
