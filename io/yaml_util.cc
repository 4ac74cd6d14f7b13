#include "io/yaml_util.h"

#include <filesystem>

#include "io/error.h"

namespace rigcal {

void CheckKeys(const cv::FileNode& node, const std::set<std::string>& allowed, const std::string& file,
               const std::string& where) {
  for (const std::string& key : node.keys()) {
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw Error(file, "unknown key '" + where + key + "' (known here: " + list + ")");
    }
  }
}

double ReadNumber(const cv::FileNode& node, const std::string& file, const std::string& key) {
  if (node.empty()) throw Error(file, "missing key '" + key + "'");
  if (!node.isInt() && !node.isReal()) throw Error(file, "'" + key + "' is not a number");
  return static_cast<double>(node);
}

double ReadNumberOr(const cv::FileNode& node, double fallback, const std::string& file, const std::string& key) {
  return node.empty() ? fallback : ReadNumber(node, file, key);
}

std::string ReadStringOr(const cv::FileNode& node, const std::string& fallback, const std::string& file,
                         const std::string& key) {
  if (node.empty()) return fallback;
  if (!node.isString()) throw Error(file, "'" + key + "' is not a string");
  return static_cast<std::string>(node);
}

std::vector<double> ReadNumbers(const cv::FileNode& node, int n, const std::string& file, const std::string& key) {
  if (node.empty()) throw Error(file, "missing key '" + key + "'");
  std::vector<double> out;
  if (node.isSeq()) {
    for (const auto& v : node) {
      if (!v.isInt() && !v.isReal()) throw Error(file, "'" + key + "' has an entry that is not a number");
      out.push_back(static_cast<double>(v));
    }
  } else if (node.isInt() || node.isReal()) {
    out.push_back(static_cast<double>(node));
  } else {
    throw Error(file, "'" + key + "' is not a list of numbers");
  }
  if (n >= 0 && static_cast<int>(out.size()) != n)
    throw Error(file, "'" + key + "' needs " + std::to_string(n) + " numbers, has " + std::to_string(out.size()));
  return out;
}

void CheckReadableFile(const std::string& path, const std::string& what, std::uintmax_t max_bytes) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)
    throw Error(path, "cannot be read (" + what + "): " + ec.message());
  if (!std::filesystem::exists(st)) throw Error(path, "missing (" + what + ")");
  if (!std::filesystem::is_regular_file(st))
    throw Error(path, "not a regular file (" + what + "; a directory, FIFO or device is not read)");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(path, "cannot be read (" + what + "): " + ec.message());
  if (size > max_bytes) throw Error(path, "is " + std::to_string(size) + " bytes, more than a " + what + " can be");
}

cv::FileStorage OpenForReading(const std::string& path, const std::string& what) {
  CheckReadableFile(path, what);
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw Error(path, "cannot open " + what);
  } catch (const cv::Exception&) {
    throw Error(path, "not a readable OpenCV FileStorage YAML file (" + what + ")");
  }
  return fs;
}

}  // namespace rigcal
