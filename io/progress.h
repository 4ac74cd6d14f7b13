// A line that says where a long command is (a stage begun or ended, detection's count). It goes to
// the log like any other line; `rigcal calibrate` also shows it on the console, where the rest of the
// log's detail is left to CALIB.log (tools/log_routing.h).
#pragma once

#include <string>

namespace rigcal {

void Progress(const std::string& line);

// The file that Progress logs from: how a log sink tells progress from detail.
extern const char kProgressSourceFile[];

}  // namespace rigcal
