#include "io/yaml_util.h"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include <yaml-cpp/yaml.h>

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

YAML::Node ParseYamlText(const std::string& text, const std::string& path, const std::string& what) {
  // OpenCV's "%YAML:1.0" is not a directive yaml-cpp knows: the first line goes.
  const bool directive = text.rfind("%YAML", 0) == 0;
  const std::string body = directive ? text.substr(std::min(text.size(), text.find('\n') + 1)) : text;
  try {
    return YAML::Load(body);
  } catch (const YAML::Exception& e) {
    throw Error(path, "not valid YAML (" + what + "): " + e.msg + " at line " + std::to_string(e.mark.line + 1 + (directive ? 1 : 0)) +
                          ", column " + std::to_string(e.mark.column + 1));
  }
}

// OpenCV 4.6's YAML parser never returns on some malformed text (an indented key followed by a
// line starting with "-x" at column 0; found by fuzzing, docs/robustness.md) and accepts others a
// YAML parser refuses. Hand-written files (up to 512 KB) are judged by yaml-cpp first, for a message
// with the line; yaml-cpp takes 1.6 s on a 5.7 MB calibration, so larger files (rigcal's own) go to
// OpenCV alone, under OpenWithDeadline.
void CheckYamlSyntax(const std::string& text, const std::string& path, const std::string& what) {
  constexpr size_t kMaxChecked = 512u << 10;
  if (text.size() <= kMaxChecked) ParseYamlText(text, path, what);
}

// OpenCV's parse on a thread of its own, waited for at most 10 s + 2 s per MB (a 5.7 MB calibration
// parses in 0.3 s). Some malformed text makes OpenCV 4.6's YAML parser loop for ever (found by
// fuzzing: docs/robustness.md); then the command gets an error naming the file, and the parse is
// abandoned on its thread (it ends with the process). RIGCAL_PARSE_DEADLINE_S overrides the limit
// (the fuzz harnesses use 1 s).
cv::FileStorage OpenWithDeadline(const std::string& path, const std::string& what) {
  struct Parse {
    std::mutex m;
    std::condition_variable done_cv;
    bool done = false;
    cv::FileStorage fs;
    std::string error;
  };
  auto parse = std::make_shared<Parse>();
  std::thread([parse, path, what] {
    cv::FileStorage fs;
    std::string error;
    try {
      if (!fs.open(path, cv::FileStorage::READ)) error = "cannot open " + what;
    } catch (const std::exception&) {
      // cv::Exception, and std::length_error from OpenCV's parser on some malformed keys (fuzzing)
      error = "not a readable OpenCV FileStorage YAML file (" + what + ")";
    }
    std::lock_guard<std::mutex> lock(parse->m);
    parse->fs = fs, parse->error = error, parse->done = true;
    parse->done_cv.notify_all();
  }).detach();
  std::error_code ec;
  const double mb = static_cast<double>(std::filesystem::file_size(path, ec)) / (1 << 20);
  double limit = 10.0 + 2.0 * (ec ? 0.0 : mb);
  if (const char* env = std::getenv("RIGCAL_PARSE_DEADLINE_S")) limit = std::max(0.1, std::atof(env));
  std::unique_lock<std::mutex> lock(parse->m);
  if (!parse->done_cv.wait_for(lock, std::chrono::duration<double>(limit), [&] { return parse->done; }))
    throw Error(path, "OpenCV's YAML parser did not finish within " + std::to_string(static_cast<int>(limit)) +
                          " s: the file is malformed (" + what + ")");
  if (!parse->error.empty()) throw Error(path, parse->error);
  return parse->fs;
}

cv::FileStorage OpenForReading(const std::string& path, const std::string& what) {
  CheckReadableFile(path, what);
  {
    std::ifstream in(path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.find('\0') != std::string::npos) throw Error(path, "holds binary data (a NUL byte): not a YAML text file (" + what + ")");
    const std::string dup = FindDuplicateKey(text);
    if (!dup.empty()) throw Error(path, "the key '" + dup + "' is given twice (" + what + ")");
    CheckYamlSyntax(text, path, what);
  }
  return OpenWithDeadline(path, what);
}

void CheckMatrixNode(const cv::FileNode& node, const std::string& file, const std::string& key) {
  if (!node.isMap() || node["rows"].empty() || node["cols"].empty()) return;
  const double rows = ReadNumber(node["rows"], file, key + ".rows"), cols = ReadNumber(node["cols"], file, key + ".cols");
  const cv::FileNode data = node["data"];
  const double n = data.isSeq() ? static_cast<double>(data.size()) : -1;
  if (!(rows >= 0 && cols >= 0) || rows * cols != n)
    throw Error(file, "'" + key + "' is " + std::to_string(static_cast<long long>(rows)) + "x" +
                          std::to_string(static_cast<long long>(cols)) + " but holds " + std::to_string(static_cast<long long>(n)) + " values");
}

void ThrowMalformed(const std::string& path, const std::string& what, const cv::Exception& e) {
  const std::string m = e.what();
  if (m.find("isMap()") != std::string::npos)
    throw Error(path, "a value or a list where a mapping (key: value) belongs (" + what + ")");
  if (m.find("isSeq()") != std::string::npos) throw Error(path, "a value or a mapping where a list belongs (" + what + ")");
  throw Error(path, "malformed " + what + " (" + ShortOpenCvMessage(m) + ")");
}

}  // namespace rigcal
