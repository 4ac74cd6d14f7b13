// Netpbm P5 greymaps as Kinect tools write them (Herrera's toolbox: raw disparity, 16 bit, big-endian
// as the format says), read by hand so that a wrong file gets a clear reason: not P5, 8 bit where 16
// are needed, truncated, or bytes in the wrong order (values above the header's maxval that fit once
// swapped).
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace rigcal {

// Throws rigcal::Error naming `path` and the problem.
cv::Mat1w ReadPgm16(const std::string& path);

}  // namespace rigcal
