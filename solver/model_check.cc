#include "solver/model_check.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

namespace rigcal {

std::string ModelCheckFlag::Describe(const std::string& unit) const {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3) << type << ", " << where << ": mean residual " << std::showpos << mean
    << std::noshowpos << " " << unit << " over " << count << " residuals, " << std::setprecision(1) << std::abs(z)
    << " standard errors";
  return s.str();
}

namespace {

struct Pool {
  double sum_n = 0, sum_p = 0;  // clipped normalised and physical sums
  int n = 0;
};

void Test(const std::string& type, const std::string& where, const Pool& pool, const ModelCheckOptions& o, ModelCheck* out) {
  if (pool.n < 20) return;
  ++out->pools;
  const double mean = pool.sum_n / pool.n;
  const double z = mean * std::sqrt(static_cast<double>(pool.n));
  if (std::abs(z) > o.z_threshold && std::abs(mean) > o.min_mean) out->flags.push_back({type, where, pool.n, pool.sum_p / pool.n, z});
}

std::string Region(int rx, int ry, int w, int h, const ModelCheckOptions& o) {
  std::ostringstream s;
  s << "region u " << rx * w / o.regions_x << "-" << (rx + 1) * w / o.regions_x << ", v " << ry * h / o.regions_y << "-"
    << (ry + 1) * h / o.regions_y;
  return s.str();
}

}  // namespace

ModelCheck CheckModel(const JointProblem& p, const ResidualValues& v, const ModelCheckOptions& o) {
  ModelCheck out;
  const JointBlocks& b = p.blocks();
  // (type, region or frame) -> pool; corners pool their u and v components separately.
  std::map<std::pair<std::string, std::string>, Pool> pools;
  for (size_t i = 0; i < p.infos().size(); ++i) {
    const ResidualInfo& info = p.infos()[i];
    const bool depth = IsDepthKind(info.kind);
    cv::Size size(b.dmap.width, b.dmap.height);
    std::string type = "depth";
    if (!depth) {
      const char* cam = info.kind == ResidualKind::kLeft ? "left" : info.kind == ResidualKind::kRight ? "right" : "ir";
      auto it = p.input().image_sizes.find(cam);
      size = it != p.input().image_sizes.end() ? it->second : cv::Size();
      type = ResidualKindName(info.kind);
    }
    const std::string frame = info.kind == ResidualKind::kWallDepth ? "wall " + b.wall_stems[info.frame] : "frame " + b.stems[info.frame];
    std::string region;
    if (size.width > 0 && size.height > 0) {
      const int rx = std::clamp(static_cast<int>(info.where.x() * o.regions_x / size.width), 0, o.regions_x - 1);
      const int ry = std::clamp(static_cast<int>(info.where.y() * o.regions_y / size.height), 0, o.regions_y - 1);
      region = Region(rx, ry, size.width, size.height, o);
    }
    for (int j = 0; j < (depth ? 1 : 2); ++j) {
      const double r = std::clamp(v.normalised[v.first[i] + j], -o.clip, o.clip);
      const double phys = v.physical[v.first[i] + j];
      const std::string t = depth ? type : type + (j == 0 ? " (u)" : " (v)");
      for (const std::string& where : {frame, region}) {
        if (where.empty()) continue;
        Pool& pool = pools[{t, where}];
        pool.sum_n += r, pool.sum_p += phys, ++pool.n;
      }
    }
  }
  for (const auto& [key, pool] : pools) Test(key.first, key.second, pool, o, &out);
  std::sort(out.flags.begin(), out.flags.end(), [](const auto& a, const auto& b) { return std::abs(a.z) > std::abs(b.z); });
  return out;
}

}  // namespace rigcal
