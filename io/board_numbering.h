// A board that looks the same turned by 180 degrees (cols + rows even, e.g. iai_kinect2's 5x7): its
// colours cannot say which end is corner 0, so each camera's detection may number it from either end
// (io/detect.h). A single camera may; the cameras of one frame must agree, or the rig's relative pose
// comes out turned by 180 degrees about the board. This decides it by geometry (CONTRACT.md, "board").
#pragma once

#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "io/corners_file.h"
#include "residuals/board.h"

namespace rigcal {

// For each camera besides the reference (left, else the first), over the frames it shares with the
// reference: each frame's relative rotation from a PnP pose in both cameras (a pinhole guess of each
// camera from its own views, cv::initCameraMatrix2D), with the camera's numbering as detected or
// turned by 180 degrees; the rotation most frames agree on (within 20 deg) decides, and the frames
// whose detection disagrees with it are renumbered. Complete boards only. Returns one line per camera
// that needed it ("ir: 7 of 23 frames renumbered ..."); nothing for boards that are not symmetric.
std::vector<std::string> AgreeBoardNumbering(const BoardSpec& board, const std::map<std::string, cv::Size>& image_sizes,
                                             std::vector<CornerObservation>* corners);

}  // namespace rigcal
