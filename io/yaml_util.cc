#include "io/yaml_util.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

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
  const double v = static_cast<double>(node);
  // .nan and .inf are YAML numbers, but no setting of rigcal means them (a NaN noise simulated
  // garbage without a word once).
  if (!std::isfinite(v)) throw Error(file, "'" + key + "' is not a finite number");
  return v;
}

double ReadNumberOr(const cv::FileNode& node, double fallback, const std::string& file, const std::string& key) {
  return node.empty() ? fallback : ReadNumber(node, file, key);
}

int ReadInt(const cv::FileNode& node, const std::string& file, const std::string& key, int lo, int hi) {
  const double v = ReadNumber(node, file, key);
  if (!(v >= lo && v <= hi) || v != std::floor(v)) {
    std::ostringstream s;
    s << "'" << key << "' is " << v << ": expected a whole number in [" << lo << ", " << hi << "]";
    throw Error(file, s.str());
  }
  return static_cast<int>(v);
}

int ReadIntOr(const cv::FileNode& node, int fallback, const std::string& file, const std::string& key, int lo, int hi) {
  return node.empty() ? fallback : ReadInt(node, file, key, lo, hi);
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
      if (!std::isfinite(static_cast<double>(v))) throw Error(file, "'" + key + "' has an entry that is not a finite number");
      out.push_back(static_cast<double>(v));
    }
  } else if (node.isInt() || node.isReal()) {
    if (!std::isfinite(static_cast<double>(node))) throw Error(file, "'" + key + "' is not a finite number");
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

namespace {

struct MapFrame {
  int indent;                 // block mappings: the keys' column; flow mappings: -1
  std::string name;           // the key that opened it, for messages
  std::set<std::string> keys;
};

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::string Unquote(std::string k) {
  k = Trim(k);
  if (k.size() >= 2 && (k.front() == '"' || k.front() == '\'') && k.back() == k.front()) k = k.substr(1, k.size() - 2);
  return k;
}

}  // namespace

std::string FindDuplicateKey(const std::string& text) {
  std::vector<MapFrame> block;  // open block mappings, innermost last
  struct Flow {
    char type;
    MapFrame map;
    bool expect_key = true;
    std::string token;
  };
  std::vector<Flow> flow;  // open flow collections across lines
  std::string last_key;
  auto add = [](MapFrame* m, const std::string& key) { return !m->keys.insert(key).second; };
  auto path = [](const std::string& parent, const std::string& key) { return parent.empty() ? key : parent + "." + key; };
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    size_t i = 0;
    if (flow.empty()) {
      const size_t first = line.find_first_not_of(' ');
      if (first == std::string::npos || line[first] == '#' || line[first] == '%' || line.compare(first, 3, "---") == 0) continue;
      int indent = static_cast<int>(first);
      i = first;
      bool item = false;
      while (i + 1 < line.size() && line[i] == '-' && line[i + 1] == ' ') {  // "- key: ..." opens a new mapping
        item = true;
        i = line.find_first_not_of(' ', i + 1);
        if (i == std::string::npos) break;
        indent = static_cast<int>(i);
      }
      if (i == std::string::npos) continue;
      while (!block.empty() && (block.back().indent > indent || (item && block.back().indent == indent))) block.pop_back();
      // A block key: text up to ": " (or ':' at the end) before any flow or quote.
      size_t colon = std::string::npos;
      for (size_t j = i; j < line.size(); ++j) {
        const char c = line[j];
        if (c == '{' || c == '[' || c == '#' || c == '"' || c == '\'') break;
        if (c == ':' && (j + 1 == line.size() || line[j + 1] == ' ')) {
          colon = j;
          break;
        }
      }
      if (colon != std::string::npos) {
        const std::string key = Unquote(line.substr(i, colon - i));
        if (block.empty() || block.back().indent < indent) {
          std::string parent;
          for (const auto& b : block) parent = path(parent, b.name);
          block.push_back({indent, path(parent, last_key), {}});
        }
        if (add(&block.back(), key)) return path(block.back().name, key);
        last_key = key;
        i = colon + 1;
      }
    }
    // Flow collections (and the rest of a block line), character by character.
    char quote = 0;
    for (; i < line.size(); ++i) {
      const char c = line[i];
      if (quote) {
        if (c == quote) quote = 0;
        else if (!flow.empty() && flow.back().type == '{' && flow.back().expect_key) flow.back().token += c;
        continue;
      }
      if (c == '#' && (i == 0 || line[i - 1] == ' ')) break;
      if (c == '"' || c == '\'') {
        quote = c;
        continue;
      }
      if (c == '{' || c == '[') {
        std::string name = block.empty() ? last_key : path(block.back().name, last_key);
        if (!flow.empty()) name = flow.back().map.name + (flow.back().type == '{' ? "." + Trim(flow.back().token) : "[]");
        Flow f{c, {-1, name, {}}, true, ""};
        flow.push_back(f);
        continue;
      }
      if (flow.empty()) continue;
      Flow& f = flow.back();
      if (c == '}' || c == ']') {
        flow.pop_back();
        continue;
      }
      if (f.type != '{') continue;
      if (c == ',') {
        f.expect_key = true, f.token.clear();
      } else if (c == ':' && f.expect_key && (i + 1 == line.size() || line[i + 1] == ' ')) {
        const std::string key = Unquote(f.token);
        if (add(&f.map, key)) return path(f.map.name, key);
        f.expect_key = false;
      } else if (f.expect_key) {
        f.token += c;
      }
    }
  }
  return "";
}

cv::FileStorage OpenForReading(const std::string& path, const std::string& what) {
  CheckReadableFile(path, what);
  {
    std::ifstream in(path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string dup = FindDuplicateKey(text);
    if (!dup.empty()) throw Error(path, "the key '" + dup + "' is given twice (" + what + ")");
  }
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw Error(path, "cannot open " + what);
  } catch (const cv::Exception&) {
    throw Error(path, "not a readable OpenCV FileStorage YAML file (" + what + ")");
  }
  return fs;
}

}  // namespace rigcal
