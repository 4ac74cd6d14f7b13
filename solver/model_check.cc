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

ModelCheck CheckResiduals(const std::vector<CheckedResidual>& residuals, const ModelCheckOptions& o) {
  ModelCheck out;
  // (type, region or frame) -> pool.
  std::map<std::pair<std::string, std::string>, Pool> pools;
  for (const CheckedResidual& r : residuals) {
    std::string region;
    if (r.image.width > 0 && r.image.height > 0) {
      const int rx = std::clamp(static_cast<int>(r.where.x() * o.regions_x / r.image.width), 0, o.regions_x - 1);
      const int ry = std::clamp(static_cast<int>(r.where.y() * o.regions_y / r.image.height), 0, o.regions_y - 1);
      region = Region(rx, ry, r.image.width, r.image.height, o);
    }
    const double clipped = std::clamp(r.normalised, -o.clip, o.clip);
    for (const std::string& where : {r.frame, region}) {
      if (where.empty()) continue;
      Pool& pool = pools[{r.type, where}];
      pool.sum_n += clipped, pool.sum_p += r.physical, ++pool.n;
    }
  }
  for (const auto& [key, pool] : pools) Test(key.first, key.second, pool, o, &out);
  std::sort(out.flags.begin(), out.flags.end(), [](const auto& a, const auto& b) { return std::abs(a.z) > std::abs(b.z); });
  return out;
}

ModelCheck CheckModel(const JointProblem& p, const ResidualValues& v, const ModelCheckOptions& o) {
  const JointBlocks& b = p.blocks();
  std::vector<CheckedResidual> all;
  for (size_t i = 0; i < p.infos().size(); ++i) {
    const ResidualInfo& info = p.infos()[i];
    const bool depth = IsDepthKind(info.kind);
    CheckedResidual r;
    r.where = info.where;
    r.frame = info.kind == ResidualKind::kWallDepth ? "wall " + b.wall_stems[info.frame] : "frame " + b.stems[info.frame];
    if (depth) {
      r.image = cv::Size(b.dmap.width, b.dmap.height);
    } else {
      const char* cam = info.kind == ResidualKind::kLeft ? "left" : info.kind == ResidualKind::kRight ? "right" : "ir";
      auto it = p.input().image_sizes.find(cam);
      if (it != p.input().image_sizes.end()) r.image = it->second;
    }
    for (int j = 0; j < (depth ? 1 : 2); ++j) {
      r.type = depth ? "depth" : std::string(ResidualKindName(info.kind)) + (j == 0 ? " (u)" : " (v)");
      r.normalised = v.normalised[v.first[i] + j];
      r.physical = v.physical[v.first[i] + j];
      all.push_back(r);
    }
  }
  return CheckResiduals(all, o);
}

}  // namespace rigcal
