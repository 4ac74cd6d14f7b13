#include "io/study_spec.h"

#include <filesystem>
#include <sstream>

#include "io/error.h"
#include "io/yaml_util.h"

namespace rigcal {

namespace {

// A scalar node as text: numbers without trailing zeros, strings as they are.
std::string NodeText(const cv::FileNode& n, const std::string& file, const std::string& key) {
  if (n.isString()) return static_cast<std::string>(n);
  if (n.isInt()) return std::to_string(static_cast<int>(n));
  if (n.isReal()) {
    std::ostringstream s;
    s << static_cast<double>(n);
    return s.str();
  }
  throw Error(file, key + " must be a number or a string");
}

}  // namespace

StudySpec ReadStudySpec(const std::string& path) {
  return GuardFileNodes(path, "study spec", [&] {
    cv::FileStorage fs = OpenForReading(path, "study spec");
    const cv::FileNode root = fs.root();
    CheckKeys(root, {"name", "scenario", "realizations", "seed", "set", "sweep"}, path, "");
    StudySpec spec;
    spec.path = path;
    spec.name = ReadStringOr(root["name"], std::filesystem::path(path).stem().string(), path, "name");
    const std::string sc = ReadStringOr(root["scenario"], "", path, "scenario");
    if (sc.empty()) throw Error(path, "scenario (the base scenario file) is required");
    const std::filesystem::path sp(sc);
    spec.scenario_path = sp.is_absolute() ? sc : (std::filesystem::path(path).parent_path() / sp).lexically_normal().string();
    spec.scenario = ReadScenario(spec.scenario_path);
    const double r = ReadNumberOr(root["realizations"], 10, path, "realizations");
    if (!(r >= 1 && r <= 100000) || r != static_cast<int>(r)) throw Error(path, "realizations must be a whole number >= 1");
    spec.realizations = static_cast<int>(r);
    const double seed = ReadNumberOr(root["seed"], 1, path, "seed");
    if (!(seed >= 0) || seed != static_cast<double>(static_cast<uint64_t>(seed))) throw Error(path, "seed must be a whole number >= 0");
    spec.seed = static_cast<uint64_t>(seed);
    const cv::FileNode set = root["set"];
    if (!set.empty() && !set.isNone()) {
      if (!set.isMap()) throw Error(path, "set must be a map of setting: value");
      for (const auto& n : set) spec.fixed.emplace_back(n.name(), NodeText(n, path, "set." + n.name()));
    }
    const cv::FileNode sweep = root["sweep"];
    if (!sweep.empty() && !sweep.isNone()) {
      if (!sweep.isMap()) throw Error(path, "sweep must be a map of setting: [values]");
      for (const auto& n : sweep) {
        std::vector<std::string> values;
        if (n.isSeq()) {
          int i = 0;
          for (const auto& v : n) values.push_back(NodeText(v, path, "sweep." + n.name() + "[" + std::to_string(i++) + "]"));
        } else {
          values.push_back(NodeText(n, path, "sweep." + n.name()));
        }
        if (values.empty()) throw Error(path, "sweep." + n.name() + " has no values");
        spec.sweep.emplace_back(n.name(), values);
      }
    }
    for (const auto& [k, v] : spec.fixed)
      for (const auto& [sk, sv] : spec.sweep)
        if (k == sk) throw Error(path, k + " is both set and swept");
    return spec;
  });
}

}  // namespace rigcal
