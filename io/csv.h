// CSV files for results that grow run by run: read (quoted fields), and append one whole line at a
// time, flushed, so that an interrupted writer leaves every finished row intact.
#pragma once

#include <fstream>
#include <string>
#include <vector>

namespace rigcal {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // each the header's length
  bool dropped_partial_line = false;           // the file ended inside a line (an interrupted write)
};

// Throws rigcal::Error naming the file for a row whose field count differs from the header's.
CsvTable ReadCsv(const std::string& path);

std::string CsvLine(const std::vector<std::string>& fields);  // with quoting, ending in '\n'

class CsvAppender {
 public:
  // Starts `path` with `header` when it does not exist; otherwise rewrites it (atomically) with
  // `header` and `keep` when the file had a partial last line, else appends to it.
  CsvAppender(const std::string& path, const std::vector<std::string>& header,
              const std::vector<std::vector<std::string>>& keep, bool rewrite);
  void Append(const std::vector<std::string>& fields);  // one line, flushed; throws on a write error

 private:
  std::string path_;
  std::ofstream out_;
};

}  // namespace rigcal
