// rigcal staged DATASET --out CALIB: the paper's staged OpenCV procedure.
#include <iostream>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/atomic_file.h"
#include "io/calibration_file.h"
#include "io/calibration_input.h"
#include "solver/staged/staged.h"
#include "tools/command.h"

DEFINE_string(stereo_model, "", "force the stereo pair's model: fisheye or pinhole (default: the dataset's)");
DEFINE_bool(compare_models, true, "also calibrate the stereo pair with the other model for Table 1");
DECLARE_double(balance);
DECLARE_double(fov_scale);
DEFINE_string(report, "", "report file (default: CALIB with .report.md)");
DEFINE_bool(redetect, false, "detect corners again even when corners.yaml exists");
DECLARE_string(out);
DECLARE_string(detector);
DECLARE_int32(threads);

namespace rigcal {
namespace {

int RunStagedCommand(const std::vector<std::string>& args) {
  if (args.size() != 1) return UsageError("staged", "expects exactly one DATASET folder");
  if (FLAGS_out.empty()) return UsageError("staged", "--out CALIB is required");
  StagedOptions options;
  options.stereo_model = FLAGS_stereo_model;
  options.compare_models = FLAGS_compare_models;
  options.rectify_balance = FLAGS_balance;
  options.rectify_fov_scale = FLAGS_fov_scale;
  options.threads = FLAGS_threads;
  const std::string problem = options.Validate();
  if (!problem.empty()) return UsageError("staged", problem);
  InputOptions in_opts;
  in_opts.threads = FLAGS_threads;
  in_opts.use_corner_cache = !FLAGS_redetect;
  if (!ParseDetector(FLAGS_detector, &in_opts.detect.detector)) return UsageError("staged", "--detector must be sb or classic");
  const Dataset ds = LoadDataset(args[0]);
  {
    const std::string report = FLAGS_report.empty() ? FLAGS_out + ".report.md" : FLAGS_report;
    const std::vector<std::string> inputs = DatasetFiles(ds);
    for (const std::string& out : {FLAGS_out, report}) RefuseToOverwrite(out, inputs);
    RefuseToOverwrite(report, {FLAGS_out});
    for (const std::string& out : {FLAGS_out, report}) CheckOutputFile(out);
  }
  const CalibrationInput in = InputFromDataset(ds, in_opts);
  for (const auto& p : in.problems) LOG(WARNING) << p;
  for (const auto& n : in.notes) LOG(INFO) << n;
  const StagedResult r = RunStaged(in, options);
  for (const auto& l : r.log) LOG(WARNING) << l;
  WriteCalibration(FLAGS_out, r.calib);
  const std::string report_path = FLAGS_report.empty() ? FLAGS_out + ".report.md" : FLAGS_report;
  const std::string report = StagedReport(r, in);
  WriteFileAtomically(report_path, report);
  std::cout << report << "\nwrote " << FLAGS_out << " and " << report_path << "\n";
  CommitCornerCache(in);  // the detection is cached only now that the command has succeeded
  return 0;
}

const CommandRegistrar kRegister({"staged", "the paper's staged OpenCV calibration",
                                  "usage: rigcal staged DATASET --out CALIB\n\n"
                                  "1. cv::fisheye::calibrate per camera, cv::fisheye::stereoCalibrate, stereoRectify;\n"
                                  "2. IR: cv::calibrateCamera, then cv::stereoCalibrate against the rectified left camera;\n"
                                  "3. the paper's Table 1 figures; 4. depth shift, W and D from board and wall frames.\n"
                                  "Uses DATASET/corners.yaml when present (else detects and writes it). Writes CALIB and a\n"
                                  "report (CALIB.report.md).",
                                  {"stereo_model", "compare_models", "balance", "fov_scale", "report", "redetect", "out", "detector", "threads"},
                                  RunStagedCommand});

}  // namespace
}  // namespace rigcal
