// Output files are written whole or not at all: contents go to a temporary file beside the target,
// which is flushed and then renamed over it.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace rigcal {

// Throws rigcal::Error naming the path when the file cannot be written.
void WriteFileAtomically(const std::string& path, const std::string& contents);
// Encodes by the extension of `path` (cv::imencode) and writes atomically.
void WriteImageAtomically(const std::string& path, const cv::Mat& image);
// Creates the directory and its parents; throws rigcal::Error on failure.
void MakeDirectories(const std::string& path);

}  // namespace rigcal
