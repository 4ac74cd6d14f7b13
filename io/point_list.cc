#include "io/point_list.h"

#include <cmath>

#include "io/error.h"
#include "io/yaml_util.h"

namespace rigcal {

std::string NodeString(const cv::FileNode& n) {
  if (n.isString()) return static_cast<std::string>(n);
  if (n.isInt()) return std::to_string(static_cast<int>(n));
  return "";
}

cv::Mat ReadPointMatrix(const cv::FileNode& n, const std::string& file) {
  cv::Mat pts;
  try {
    if (!n.empty()) CheckMatrixNode(n, file, "points");
    n >> pts;
  } catch (const cv::Exception&) {
    return {};
  } catch (const Error&) {
    return {};  // rows x cols not backed by its data: this observation only is malformed
  }
  if (pts.empty() || pts.cols != 2) return {};
  pts.convertTo(pts, CV_64F);
  return pts;
}

bool AppendPoints(const cv::Mat& m, std::vector<Eigen::Vector2d>* points) {
  bool finite = true;
  for (int r = 0; r < m.rows; ++r) {
    const double u = m.at<double>(r, 0), v = m.at<double>(r, 1);
    finite = finite && std::isfinite(u) && std::isfinite(v);
    points->emplace_back(u, v);
  }
  return finite;
}

cv::Mat PointMatrix(const std::vector<Eigen::Vector2d>& points) {
  cv::Mat pts(static_cast<int>(points.size()), 2, CV_64F);
  for (size_t i = 0; i < points.size(); ++i) {
    pts.at<double>(static_cast<int>(i), 0) = points[i].x();
    pts.at<double>(static_cast<int>(i), 1) = points[i].y();
  }
  return pts;
}

}  // namespace rigcal
