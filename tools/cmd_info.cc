// rigcal info DATASET: what the loader finds in a dataset folder.
#include <iostream>

#include <gflags/gflags.h>

#include "io/dataset.h"
#include "tools/command.h"

DEFINE_bool(check_images, true, "decode every image to check it (false: trust the file names)");

namespace rigcal {
namespace {

int RunInfo(const std::vector<std::string>& args) {
  if (args.size() != 1) return UsageError("info", "expects exactly one DATASET folder");
  LoadOptions options;
  options.read_images = FLAGS_check_images;
  const Dataset ds = LoadDataset(args[0], options);
  std::cout << ds.Summary();
  return 0;
}

const CommandRegistrar kRegister({"info", "print what a dataset folder holds",
                                  "usage: rigcal info DATASET\n\n"
                                  "Loads DATASET (dataset.yaml, image folders, corners.yaml), reports per sensor\n"
                                  "how many frames it found and lists every frame it had to skip and why.",
                                  {"check_images"}, RunInfo});

}  // namespace
}  // namespace rigcal
