#include "io/progress.h"

#include <glog/logging.h>

namespace rigcal {

const char kProgressSourceFile[] = "progress.cc";

void Progress(const std::string& line) { LOG(INFO) << line; }

}  // namespace rigcal
