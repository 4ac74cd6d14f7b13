#include "io/spheres_file.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include <opencv2/core.hpp>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/point_list.h"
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
      o.camera = NodeString(node["camera"]);
      o.stem = NodeString(node["stem"]);
      if (std::find(cameras.begin(), cameras.end(), o.camera) == cameras.end()) {
        skip("camera '" + o.camera + "' is not part of the rig");
        continue;
      }
      if (o.stem.empty()) {
        skip("no stem");
        continue;
      }
      const cv::Mat pts = ReadPointMatrix(node["points"], path);
      if (pts.rows < 5) {
        skip("(" + o.camera + ", " + o.stem + ") points must be an N x 2 matrix with N >= 5 (an ellipse needs five)");
        continue;
      }
      if (!AppendPoints(pts, &o.points)) {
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
    fs << "points" << PointMatrix(o.points) << "}";
  }
  fs << "]";
  WriteFileAtomically(path, fs.releaseAndGetString());
}

}  // namespace rigcal
