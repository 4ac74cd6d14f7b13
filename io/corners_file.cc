#include "io/corners_file.h"
#include "io/yaml_util.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include <opencv2/core.hpp>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/point_list.h"

namespace rigcal {

std::vector<CornerObservation> ReadCorners(const std::string& path, const BoardSpec& board,
                                           const std::vector<std::string>& cameras,
                                           std::vector<std::string>* problems) {
  return GuardFileNodes(path, "corners file", [&]() -> std::vector<CornerObservation> {
    const cv::FileStorage fs = OpenForReading(path, "corners file");  // keys given twice refused
    const cv::FileNode list = fs["observations"];
    if (list.empty()) return {};
    if (!list.isSeq()) throw Error(path, "'observations' is not a list");
    std::vector<CornerObservation> out;
    std::set<std::pair<std::string, std::string>> seen_views;  // (camera, stem): one observation each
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
      CornerObservation o;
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
      if (pts.empty()) {
        skip("(" + o.camera + ", " + o.stem + ") points must be an N x 2 matrix");
        continue;
      }
      if (!node["ids"].empty()) {
        for (const auto& id : node["ids"]) o.ids.push_back(static_cast<int>(id));
      } else {
        for (int i = 0; i < board.NumCorners(); ++i) o.ids.push_back(i);
      }
      if (static_cast<int>(o.ids.size()) != pts.rows) {
        skip("(" + o.camera + ", " + o.stem + ") has " + std::to_string(pts.rows) + " points for " +
             std::to_string(o.ids.size()) + " corner ids");
        continue;
      }
      std::set<int> seen;
      bool ok = true;
      for (int id : o.ids) {
        if (id < 0 || id >= board.NumCorners() || !seen.insert(id).second) ok = false;
      }
      if (!ok) {
        skip("(" + o.camera + ", " + o.stem + ") corner ids out of range or repeated");
        continue;
      }
      if (!AppendPoints(pts, &o.points)) {
        skip("(" + o.camera + ", " + o.stem + ") has non-finite points");
        continue;
      }
      if (!seen_views.insert({o.camera, o.stem}).second) {
        skip("a second observation of (" + o.camera + ", " + o.stem + ")");
        continue;
      }
      out.push_back(std::move(o));
    }
    return out;
  });
}

void WriteCorners(const std::string& path, const BoardSpec& board, const std::vector<CornerObservation>& obs) {
  std::string text;
  {
    cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    fs << "observations" << "[";
    for (const auto& o : obs) {
      fs << "{" << "camera" << o.camera << "stem" << o.stem;
      if (!o.Complete(board) || !std::is_sorted(o.ids.begin(), o.ids.end())) {
        fs << "ids" << "[:";
        for (int id : o.ids) fs << id;
        fs << "]";
      }
      fs << "points" << PointMatrix(o.points) << "}";
    }
    fs << "]";
    text = fs.releaseAndGetString();
  }
  WriteFileAtomically(path, text);
}

}  // namespace rigcal
