#include "io/csv.h"

#include <filesystem>
#include <sstream>

#include "io/atomic_file.h"
#include "io/error.h"

namespace rigcal {

namespace {

// Splits one line; quotes may hold commas and doubled quotes.
std::vector<std::string> SplitLine(const std::string& line) {
  std::vector<std::string> f(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') f.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else f.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      f.emplace_back();
    } else {
      f.back() += c;
    }
  }
  return f;
}

}  // namespace

CsvTable ReadCsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  CsvTable t;
  if (!text.empty() && text.back() != '\n') {
    t.dropped_partial_line = true;
    const size_t p = text.rfind('\n');
    text = p == std::string::npos ? "" : text.substr(0, p + 1);
  }
  std::istringstream lines(text);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    ++n;
    if (line.empty()) continue;
    std::vector<std::string> f = SplitLine(line);
    if (t.header.empty()) {
      t.header = f;
      continue;
    }
    if (f.size() != t.header.size())
      throw Error(path, "line " + std::to_string(n) + " has " + std::to_string(f.size()) + " fields, the header " +
                            std::to_string(t.header.size()));
    t.rows.push_back(f);
  }
  return t;
}

std::string CsvLine(const std::vector<std::string>& fields) {
  std::string s;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i) s += ',';
    const std::string& f = fields[i];
    if (f.find_first_of(",\"\n\r") == std::string::npos) {
      s += f;
      continue;
    }
    s += '"';
    for (char c : f) {
      if (c == '\n' || c == '\r') c = ' ';
      s += c == '"' ? std::string("\"\"") : std::string(1, c);
    }
    s += '"';
  }
  return s + "\n";
}

CsvAppender::CsvAppender(const std::string& path, const std::vector<std::string>& header,
                         const std::vector<std::vector<std::string>>& keep, bool rewrite)
    : path_(path) {
  if (!std::filesystem::exists(path) || rewrite) {
    std::string text = CsvLine(header);
    for (const auto& r : keep) text += CsvLine(r);
    WriteFileAtomically(path, text);
  }
  out_.open(path, std::ios::app | std::ios::binary);
  if (!out_) throw Error(path, "cannot be opened for appending");
}

void CsvAppender::Append(const std::vector<std::string>& fields) {
  out_ << CsvLine(fields);
  out_.flush();
  if (!out_) throw Error(path_, "write failed (disk full?)");
}

}  // namespace rigcal
