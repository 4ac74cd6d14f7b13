#include "io/spheres_file.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include <opencv2/core.hpp>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/yaml_util.h"

namespace rigcal {

std::vector<SphereObservation> ReadSpheres(const std::string& path, const std::vector<std::string>& cameras,
                                           std::vector<std::string>* problems) {
  return GuardFileNodes(path, "spheres file", [&]() -> std::vector<SphereObservation> {
    const cv::FileStorage fs = OpenForReading(path, "spheres file");
    const cv::FileNode list = fs["observations"];
    if (list.empty()) return {};
    if (!list.isSeq()) throw Error(path, "'observations' is not a list");
    std::vector<SphereObservation> out;
    std::set<std::pair<std::string, std::string>> seen;
    int index = 0;
    for (const auto& node : list) {
      const std::string where = path + ": observation " + std::to_string(index++);
      auto skip = [&](const std::string& why) {
        if (problems) problems->push_back(where + ": " + why + "; skipped");
      };
      if (!node.isMap()) {
        skip("not a map");
        continue;
      }
      SphereObservation o;
      o.camera = node["camera"].isString() ? static_cast<std::string>(node["camera"]) : "";
      o.stem = node["stem"].isString() ? static_cast<std::string>(node["stem"])
                                       : node["stem"].isInt() ? std::to_string(static_cast<int>(node["stem"])) : "";
      if (std::find(cameras.begin(), cameras.end(), o.camera) == cameras.end()) {
        skip("camera '" + o.camera + "' is not part of the rig");
        continue;
      }
      if (o.stem.empty()) {
        skip("no stem");
        continue;
      }
      cv::Mat pts;
      try {
        if (!node["points"].empty()) CheckMatrixNode(node["points"], path, "points");
        node["points"] >> pts;
      } catch (const cv::Exception&) {
        pts.release();
      } catch (const Error&) {
        pts.release();
      }
      if (pts.empty() || pts.cols != 2 || pts.rows < 5) {
        skip("(" + o.camera + ", " + o.stem + ") points must be an N x 2 matrix with N >= 5 (an ellipse needs five)");
        continue;
      }
      pts.convertTo(pts, CV_64F);
      bool finite = true;
      for (int r = 0; r < pts.rows; ++r) {
        const double u = pts.at<double>(r, 0), v = pts.at<double>(r, 1);
        finite = finite && std::isfinite(u) && std::isfinite(v);
        o.points.emplace_back(u, v);
      }
      if (!finite) {
        skip("(" + o.camera + ", " + o.stem + ") has non-finite points");
        continue;
      }
      if (!seen.insert({o.camera, o.stem}).second) {
        skip("a second observation of (" + o.camera + ", " + o.stem + ")");
        continue;
      }
      out.push_back(std::move(o));
    }
    return out;
  });
}

void WriteSpheres(const std::string& path, const std::vector<SphereObservation>& obs) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "observations" << "[";
  for (const auto& o : obs) {
    fs << "{" << "camera" << o.camera << "stem" << o.stem;
    cv::Mat pts(static_cast<int>(o.points.size()), 2, CV_64F);
    for (size_t i = 0; i < o.points.size(); ++i) {
      pts.at<double>(static_cast<int>(i), 0) = o.points[i].x();
      pts.at<double>(static_cast<int>(i), 1) = o.points[i].y();
    }
    fs << "points" << pts << "}";
  }
  fs << "]";
  WriteFileAtomically(path, fs.releaseAndGetString());
}

}  // namespace rigcal
