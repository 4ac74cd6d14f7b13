#include "solver/joint/model_check.h"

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
  double sum_sigma2 = 0;        // the residuals' noise variances (physical / normalised, squared)
  int sigmas = 0;               // residuals whose noise that gives (normalised not 0)
  int n = 0;
};

// A region pool's squared physical mean less what its noise alone gives (its standard error squared).
double ExcessSquare(const Pool& pool) {
  if (pool.n < 20 || pool.sigmas == 0) return NAN;
  const double mean = pool.sum_p / pool.n;
  return mean * mean - pool.sum_sigma2 / pool.sigmas / pool.n;
}

// Tests one pool; returns its z (NaN when too small to test).
double Test(const std::string& type, const std::string& where, const Pool& pool, const ModelCheckOptions& o, ModelCheck* out) {
  if (pool.n < 20) return NAN;
  ++out->pools;
  const double mean = pool.sum_n / pool.n;
  const double z = mean * std::sqrt(static_cast<double>(pool.n));
  if (std::abs(z) > o.z_threshold && std::abs(mean) > o.min_mean) out->flags.push_back({type, where, pool.n, pool.sum_p / pool.n, z});
  return z;
}

std::string Region(int rx, int ry, int w, int h, const ModelCheckOptions& o) {
  std::ostringstream s;
  s << "region u " << rx * w / o.regions_x << "-" << (rx + 1) * w / o.regions_x << ", v " << ry * h / o.regions_y << "-"
    << (ry + 1) * h / o.regions_y;
  return s.str();
}

// Pools by (type, where) names, filled through small indices: the millions of depth residuals of a
// dense calibration need no strings of their own (as CheckedResiduals, 3.25 M of them took 0.34 GB
// and 2 s at the end of a per-pixel-D run; docs/benchmarks.md).
class PoolTable {
 public:
  explicit PoolTable(const ModelCheckOptions& o) : o_(o) {}
  int Type(const std::string& name) { return Index(name, &types_, &type_index_); }
  int Where(const std::string& name) { return Index(name, &wheres_, &where_index_); }
  // The region of pixel `where` in an image of `size` (-1 without an image).
  int RegionOf(const Eigen::Vector2d& where, cv::Size size) {
    if (size.width <= 0 || size.height <= 0) return -1;
    const int rx = std::clamp(static_cast<int>(where.x() * o_.regions_x / size.width), 0, o_.regions_x - 1);
    const int ry = std::clamp(static_cast<int>(where.y() * o_.regions_y / size.height), 0, o_.regions_y - 1);
    std::vector<int>& cells = regions_[{size.width, size.height}];
    if (cells.empty()) cells.assign(o_.regions_x * o_.regions_y, -1);
    int& w = cells[ry * o_.regions_x + rx];
    if (w < 0) w = Where(Region(rx, ry, size.width, size.height, o_));
    return w;
  }
  // Into the pool of (type, where) and of (type, region), each unless -1.
  void Add(int type, int where, int region, double normalised, double physical) {
    if (!std::isfinite(normalised) || !std::isfinite(physical)) return;  // no value (JointProblem::Residuals)
    const double clipped = std::clamp(normalised, -o_.clip, o_.clip);
    if (pools_.size() <= static_cast<size_t>(type)) pools_.resize(type + 1);
    std::vector<Pool>& row = pools_[type];
    for (int w : {where, region}) {
      if (w < 0) continue;
      if (row.size() <= static_cast<size_t>(w)) row.resize(wheres_.size());
      Pool& pool = row[w];
      pool.sum_n += clipped, pool.sum_p += physical, ++pool.n;
      if (normalised != 0.0) pool.sum_sigma2 += (physical / normalised) * (physical / normalised), ++pool.sigmas;
    }
  }
  // Every pool tested in the order of its names; flags by size.
  ModelCheck Finish() const {
    std::map<std::pair<std::string, std::string>, const Pool*> named;
    for (size_t t = 0; t < pools_.size(); ++t)
      for (size_t w = 0; w < pools_[t].size(); ++w)
        if (pools_[t][w].n > 0) named[{types_[t], wheres_[w]}] = &pools_[t][w];
    ModelCheck out;
    std::map<std::string, std::pair<double, int>> z2, excess;  // per type: sum of z^2 / of the excess, pools
    for (const auto& [key, pool] : named) {
      const double z = Test(key.first, key.second, *pool, o_, &out);
      if (std::isfinite(z)) z2[key.first].first += z * z, ++z2[key.first].second;
      const double e = key.second.rfind("region", 0) == 0 ? ExcessSquare(*pool) : NAN;
      if (std::isfinite(e)) excess[key.first].first += e, ++excess[key.first].second;
    }
    for (const auto& [type, s] : excess) out.structure[type] = std::sqrt(std::max(0.0, s.first / s.second));
    for (const auto& [type, s] : z2) {
      const double mean = s.first / s.second;
      out.dispersion[type] = s.second >= 4 && mean > 1.0 + 3.0 * std::sqrt(2.0 / s.second) ? std::sqrt(mean) : 1.0;
    }
    std::sort(out.flags.begin(), out.flags.end(), [](const auto& a, const auto& b) { return std::abs(a.z) > std::abs(b.z); });
    return out;
  }

 private:
  static int Index(const std::string& name, std::vector<std::string>* names, std::map<std::string, int>* index) {
    const auto [it, added] = index->emplace(name, static_cast<int>(names->size()));
    if (added) names->push_back(name);
    return it->second;
  }
  const ModelCheckOptions& o_;
  std::vector<std::string> types_, wheres_;
  std::map<std::string, int> type_index_, where_index_;
  std::map<std::pair<int, int>, std::vector<int>> regions_;  // image size -> region cell -> where
  std::vector<std::vector<Pool>> pools_;                      // type -> where -> pool
};

}  // namespace

double ModelCheck::Dispersion(ResidualKind kind) const {
  auto get = [&](const std::string& type) {
    auto it = dispersion.find(type);
    return it == dispersion.end() ? 1.0 : it->second;
  };
  if (IsDepthKind(kind)) return get("depth");
  const std::string name = ResidualKindName(kind);
  return std::max(get(name + " (u)"), get(name + " (v)"));
}

ModelCheck CheckResiduals(const std::vector<CheckedResidual>& residuals, const ModelCheckOptions& o) {
  PoolTable pools(o);
  for (const CheckedResidual& r : residuals)
    pools.Add(pools.Type(r.type), r.frame.empty() ? -1 : pools.Where(r.frame), pools.RegionOf(r.where, r.image), r.normalised, r.physical);
  return pools.Finish();
}

ModelCheck CheckModel(const JointProblem& p, const ResidualValues& v, const ModelCheckOptions& o) {
  const JointBlocks& b = p.blocks();
  PoolTable pools(o);
  // Names made once per type and frame; the residuals go in by index.
  int types[kNumResidualKinds][2];
  for (int k = 0; k < kNumResidualKinds; ++k) {
    const ResidualKind kind = static_cast<ResidualKind>(k);
    for (int j = 0; j < 2; ++j)
      types[k][j] = pools.Type(IsDepthKind(kind) ? "depth" : std::string(ResidualKindName(kind)) + (j == 0 ? " (u)" : " (v)"));
  }
  std::vector<int> frame_where(b.stems.size(), -1), wall_where(b.wall_stems.size(), -1);
  for (size_t i = 0; i < p.infos().size(); ++i) {
    const ResidualInfo& info = p.infos()[i];
    const bool depth = IsDepthKind(info.kind);
    const bool wall = info.kind == ResidualKind::kWallDepth;
    int& where = wall ? wall_where[info.frame] : frame_where[info.frame];
    if (where < 0) where = pools.Where(wall ? "wall " + b.wall_stems[info.frame] : "frame " + b.stems[info.frame]);
    cv::Size image(b.dmap.width, b.dmap.height);
    if (!depth) {
      const char* cam = info.kind == ResidualKind::kLeft ? "left" : info.kind == ResidualKind::kRight ? "right" : "ir";
      auto it = p.input().image_sizes.find(cam);
      image = it != p.input().image_sizes.end() ? it->second : cv::Size();
    }
    const int region = pools.RegionOf(info.where, image);
    for (int j = 0; j < (depth ? 1 : 2); ++j)
      pools.Add(types[static_cast<int>(info.kind)][j], where, region, v.normalised[v.first[i] + j], v.physical[v.first[i] + j]);
  }
  return pools.Finish();
}

}  // namespace rigcal
