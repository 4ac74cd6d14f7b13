// rigcal simulate --scenario FILE --seed N --out DIR: a synthetic dataset with ground truth.
#include <chrono>
#include <iostream>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/simulate.h"
#include "tools/command.h"

DEFINE_string(scenario, "", "scenario file (see datasets/scenarios/README.md)");
DEFINE_uint64(seed, 1, "random seed; the same scenario and seed give identical files");
DEFINE_bool(overwrite, false, "replace the dataset files in a non-empty --out folder");
DECLARE_string(out);
DECLARE_int32(threads);
DEFINE_string(level, "", "override the scenario's level: image or observations");
DEFINE_bool(view_truth, false, "also write ground_truth/left and ground_truth/rectified_left: the true depth those views see");

namespace rigcal {
namespace {

int RunSimulate(const std::vector<std::string>& args) {
  if (!args.empty()) return UsageError("simulate", "takes no positional arguments");
  if (FLAGS_scenario.empty()) return UsageError("simulate", "--scenario is required");
  if (FLAGS_out.empty()) return UsageError("simulate", "--out is required");
  Scenario sc = ReadScenario(FLAGS_scenario);
  if (FLAGS_level == "image") sc.level = SimulationLevel::kImage;
  else if (FLAGS_level == "observations") sc.level = SimulationLevel::kObservations;
  else if (!FLAGS_level.empty()) return UsageError("simulate", "--level must be image or observations");
  const auto t0 = std::chrono::steady_clock::now();
  SimulateOptions options;
  options.threads = FLAGS_threads;
  options.view_truth = FLAGS_view_truth;
  int last_tenth = -1;
  options.progress = [&](int done, int total) {
    const int tenth = done * 10 / total;
    if (tenth != last_tenth) {  // called under no lock, but only ever increasing values matter here
      last_tenth = tenth;
      LOG(INFO) << "simulate: " << done << "/" << total << " images";
    }
  };
  const SimulatedDataset sim = Simulate(sc, FLAGS_seed, options);
  WriteSimulatedDataset(sim, FLAGS_out, FLAGS_overwrite);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "wrote " << FLAGS_out << ": scenario " << sc.name << ", seed " << FLAGS_seed << ", "
            << sim.board_stems.size() << " board frames, " << sim.wall_stems.size() << " wall frames, "
            << (sim.sphere_stems.empty() ? "" : std::to_string(sim.sphere_stems.size()) + " sphere frames, ")
            << (sim.scene_stems.empty() ? "" : std::to_string(sim.scene_stems.size()) + " scene frames, ") << "level "
            << (sc.level == SimulationLevel::kImage ? "image" : "observations") << ", " << seconds << " s\n";
  return 0;
}

const CommandRegistrar kRegister({"simulate", "write a synthetic dataset with ground truth from a scenario",
                                  "usage: rigcal simulate --scenario FILE --seed N --out DIR\n\n"
                                  "Writes DIR/dataset.yaml, left/ right/ ir/ images (image level) or corners.yaml\n"
                                  "(observation level), depth/ and wall/ depth maps and ground_truth.yaml. With --view_truth\n"
                                  "also ground_truth/{left,rectified_left}/<stem>.tiff (true depth in mm, 32-bit float),\n"
                                  "<stem>_mask.png (1 board, 2 background or wall, +128 where the depth sensor sees the\n"
                                  "point) and ground_truth/rectification.yaml (the true calibration's rectification).",
                                  {"scenario", "seed", "out", "overwrite", "level", "threads", "view_truth"}, RunSimulate});

}  // namespace
}  // namespace rigcal
