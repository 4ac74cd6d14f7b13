// rigcal fuse CALIB FOLDER --out DIR: the stereo pair's disparity (StereoSGBM on the rectified pair)
// and the depth sensor's (corrected and registered into the rectified left view) fused per pixel
// (solver/apply/fuse.h; docs/apply.md, "Fuse").
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>

#include <gflags/gflags.h>
#include <glog/logging.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/atomic_file.h"
#include "io/calibration_file.h"
#include "io/dataset.h"
#include "io/error.h"
#include "io/ordered_stream.h"
#include "io/parallel.h"
#include "io/rectification.h"
#include "solver/apply/apply.h"
#include "solver/apply/fuse.h"
#include "solver/evaluate/registration_sigmas.h"
#include "solver/evaluate/scene_check.h"
#include "tools/command.h"

DEFINE_int32(num_disparities, 0, "fuse: StereoSGBM's disparity range, a multiple of 16 (0: the rectified width / 8)");
DEFINE_int32(block_size, 5, "fuse: StereoSGBM's block size (odd, 3..11)");
DEFINE_double(stereo_sigma_px, 0.25, "fuse: the stereo matching's sub-pixel noise on texture (px); larger where the block has less texture");
DEFINE_double(sensor_noise_mm_at_1m, 0.0, "fuse: the depth sensor's noise at 1 m (mm), growing with Z^2; 0: estimated from each depth map (its pixels' second differences)");
DEFINE_double(agree_sigmas, 3.0, "fuse: stereo and sensor further apart than this many combined sigmas are flagged");
DECLARE_double(balance);
DECLARE_double(fov_scale);
DECLARE_double(max_step);
DECLARE_bool(fill_holes);
DECLARE_string(out);
DECLARE_int32(threads);
DECLARE_bool(strict);
DEFINE_bool(scene_check, true, "fuse: check the calibration on the scene: stereo against sensor by region and distance (DIR/scene_check.md)");
DEFINE_double(scene_stereo_floor_px, rigcal::SceneCheckOptions().stereo_floor_px,
              "fuse: the scene check's floor for the stereo's own bias (px), in quadrature with each group's standard error "
              "(measured on rendered pairs: docs/apply.md, \"Scene check\"; a real pair's gain, blur and vignetting may need more)");
DEFINE_int32(scene_block_px, rigcal::SceneCheckOptions().block_px, "fuse: the scene check's block side (px): one sample per block");

namespace rigcal {
namespace {

namespace fs = std::filesystem;

// The frames: stems of FOLDER/left with an image of the same stem in right/ and depth/.
struct Frame {
  std::string stem, left, right, depth;
};
std::vector<Frame> Frames(const fs::path& folder) {
  for (const char* sub : {"left", "right", "depth"})
    if (!fs::is_directory(folder / sub)) throw Error(folder.string(), std::string("has no folder ") + sub + "/ (fuse reads left/, right/ and depth/)");
  auto by_stem = [&](const char* sub) {
    std::map<std::string, std::string> m;
    for (const auto& e : fs::directory_iterator(folder / sub))
      if (e.is_regular_file()) m[e.path().stem().string()] = e.path().string();
    return m;
  };
  const auto l = by_stem("left"), r = by_stem("right"), d = by_stem("depth");
  std::vector<Frame> out;
  for (const auto& [stem, path] : l) {
    if (!r.count(stem) || !d.count(stem)) {
      std::cerr << "rigcal fuse: " << path << ": no " << (!r.count(stem) ? "right" : "depth") << " image of stem " << stem << "; skipped\n";
      continue;
    }
    out.push_back({stem, path, r.at(stem), d.at(stem)});
  }
  if (out.empty()) throw Error(folder.string(), "no stem has a left, a right and a depth image");
  return out;
}

// A disparity map coloured for the picture (black where there is none), over [0, max].
cv::Mat Coloured(const cv::Mat1f& d, double max) {
  cv::Mat1b g(d.size(), uchar(0));
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x)
      if (std::isfinite(d(y, x))) g(y, x) = cv::saturate_cast<uchar>(1 + 254 * d(y, x) / max);
  cv::Mat c;
  cv::applyColorMap(g, c, cv::COLORMAP_TURBO);
  c.setTo(cv::Scalar::all(0), g == 0);
  return c;
}

cv::Mat SourcePicture(const cv::Mat1b& source) {
  const cv::Vec3b colour[] = {{0, 0, 0}, {255, 160, 0}, {0, 200, 255}, {0, 200, 0}, {0, 0, 255}};  // none stereo sensor both flagged (BGR)
  cv::Mat3b c(source.size());
  for (int y = 0; y < c.rows; ++y)
    for (int x = 0; x < c.cols; ++x) c(y, x) = colour[std::min<int>(source(y, x), 4)];
  return c;
}

// One frame in flight: what it was read into, fused into and checked with, reused by later frames.
struct FuseSlot {
  ImageReadBuffer left_buffer, right_buffer, depth_buffer;
  cv::Mat left, right;
  cv::Mat1w raw;
  FusedFrame fused;
  std::vector<cv::Mat1f> moved;  // the sensor's disparity under each sigma direction (the scene check)
  cv::Mat1f registered, unused;
  cv::Mat1w depth_mm, disparity16, sigma_milli_px;
};

// The outputs of one frame, each file whole or not at all.
struct FuseWriter {
  fs::path out;
  double fb;  // focal length x baseline of the rectification (px mm)

  void Write(const std::string& stem, FuseSlot& s) const {
    const FusedDisparity& f = s.fused.fused;
    for (cv::Mat1w* m : {&s.depth_mm, &s.disparity16, &s.sigma_milli_px}) m->create(f.disparity.size()), m->setTo(0);
    double max_d = 1;
    for (int y = 0; y < f.disparity.rows; ++y)
      for (int x = 0; x < f.disparity.cols; ++x) {
        const float d = f.disparity(y, x);
        if (!(d > 0)) continue;
        s.depth_mm(y, x) = cv::saturate_cast<uint16_t>(std::round(fb / d));
        s.disparity16(y, x) = cv::saturate_cast<uint16_t>(std::round(16 * d));
        s.sigma_milli_px(y, x) = cv::saturate_cast<uint16_t>(std::round(1000 * f.sigma(y, x)));
        max_d = std::max(max_d, static_cast<double>(d));
      }
    const std::string png = stem + ".png";
    WriteImageAtomically((out / "fused_depth" / png).string(), s.depth_mm);
    WriteImageAtomically((out / "fused_disparity" / png).string(), s.disparity16);
    WriteImageAtomically((out / "sigma" / png).string(), s.sigma_milli_px);
    WriteImageAtomically((out / "source" / png).string(), f.source);
    cv::Mat grey, picture;
    cv::cvtColor(s.fused.left_rect, grey, cv::COLOR_GRAY2BGR);
    cv::hconcat(std::vector<cv::Mat>{grey, Coloured(s.fused.stereo.disparity, max_d), Coloured(s.fused.sensor, max_d),
                                     Coloured(f.disparity, max_d), SourcePicture(f.source)},
                picture);
    WriteImageAtomically((out / "side_by_side" / png).string(), picture);
  }
};

int RunFuse(const std::vector<std::string>& args) {
  if (args.size() != 2) return UsageError("fuse", "expects CALIB and a FOLDER with left/, right/ and depth/");
  if (FLAGS_out.empty()) return UsageError("fuse", "--out DIR is required");
  StereoOptions so;
  so.num_disparities = FLAGS_num_disparities, so.block_size = FLAGS_block_size, so.sigma_px = FLAGS_stereo_sigma_px;
  FusionOptions fo;
  fo.agree_sigmas = FLAGS_agree_sigmas;
  SceneCheckOptions sco;
  sco.stereo_floor_px = FLAGS_scene_stereo_floor_px, sco.block_px = FLAGS_scene_block_px;
  for (const std::string& why : {so.Validate(), fo.Validate(), sco.Validate()})
    if (!why.empty()) return UsageError("fuse", why);
  if (!(FLAGS_sensor_noise_mm_at_1m >= 0)) return UsageError("fuse", "--sensor_noise_mm_at_1m must be 0 (estimated) or positive");
  const RigCalibration calib = ReadCalibration(args[0]);
  RegistrationOptions ro;
  ro.max_step = FLAGS_max_step, ro.fill_holes = FLAGS_fill_holes;
  std::optional<FusionPipeline> pipeline;
  try {
    if (!calib.Has("right")) throw Error("the calibration has no right camera");
    pipeline.emplace(calib, ComputeRectification(calib, FLAGS_balance, FLAGS_fov_scale), ro, so, fo, FLAGS_sensor_noise_mm_at_1m);
  } catch (const Error& e) {
    throw Error(args[0], e.what());
  }
  const Rectification& rect = pipeline->rect();
  const std::vector<Frame> frames = Frames(args[1]);
  const fs::path out(FLAGS_out);
  // The scene check: the sensor registered again along each sigma direction of its registration.
  std::optional<SceneCheck> check;
  std::vector<DepthRegistration> perturbed;
  std::string sigma_note;
  if (FLAGS_scene_check) {
    check.emplace(rect.size, rect.FocalPx() * rect.BaselineMm(), sco);
    for (const RigCalibration& c : RegistrationSigmaDirections(calib, &sigma_note)) perturbed.emplace_back(c, rect, ro);
  }
  for (const char* sub : {"fused_depth", "fused_disparity", "sigma", "source", "side_by_side"}) MakeDirectories((out / sub).string());
  const auto t0 = std::chrono::steady_clock::now();
  // The frames as a stream (docs/apply.md, "Streaming"): read ahead on one thread, fused, checked and
  // written on the workers, reported in order here; every buffer kept in its slot or worker.
  const int workers = WorkerThreads(FLAGS_threads);
  std::vector<FuseSlot> slots(static_cast<size_t>(workers + 2));
  std::vector<FusionWorkspace> workspaces(static_cast<size_t>(workers));
  const FuseWriter writer{out, rect.FocalPx() * rect.BaselineMm()};
  const int n = static_cast<int>(frames.size());
  const int failed = RunOrderedStream<FuseSlot>(
      n, workers, &slots,
      [&](int i, FuseSlot& s) {
        const Frame& fr = frames[static_cast<size_t>(i)];
        ReadGreyImage(fr.left, &s.left_buffer, &s.left);
        ReadGreyImage(fr.right, &s.right_buffer, &s.right);
        ReadDepthMap(fr.depth, &s.depth_buffer, &s.raw);
      },
      [&](int i, FuseSlot& s, int w) {
        pipeline->Run(s.left, s.right, s.raw, &workspaces[static_cast<size_t>(w)], &s.fused);
        if (check) {
          s.moved.resize(perturbed.size());
          for (size_t k = 0; k < perturbed.size(); ++k) {
            perturbed[k].Register(s.raw, &s.registered);
            SensorDisparity(s.registered, rect.FocalPx(), rect.BaselineMm(), 1.0, &s.moved[k], &s.unused);
          }
          check->Add(s.fused.stereo.disparity, s.fused.stereo.sigma, s.fused.sensor, s.moved, s.fused.left_rect, s.fused.right_rect);
        }
        writer.Write(frames[static_cast<size_t>(i)].stem, s);
      },
      [&](int i, FuseSlot& s) {
        const FusedDisparity& f = s.fused.fused;
        const double px = static_cast<double>(f.disparity.total());
        std::cout << frames[static_cast<size_t>(i)].stem << ": sensor noise " << s.fused.sensor_noise_mm_at_1m << " mm at 1 m"
                  << (FLAGS_sensor_noise_mm_at_1m == 0 ? " (estimated)" : "") << "; both " << 100 * f.both / px << "%, flagged "
                  << 100 * f.flagged / px << "%, stereo only " << 100 * f.stereo_only / px << "%, sensor only " << 100 * f.sensor_only / px << "%\n";
        if ((i + 1) % 50 == 0 || i + 1 == n) LOG(INFO) << "fuse: " << i + 1 << "/" << n << " frames";
      },
      [&](int i, const std::string& what) {
        const Frame& fr = frames[static_cast<size_t>(i)];
        const bool named = what.rfind(fr.left, 0) == 0 || what.rfind(fr.right, 0) == 0 || what.rfind(fr.depth, 0) == 0;
        std::cerr << (named ? what : fr.left + ": " + what)
                  << "; skipped\n";
      });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "fused " << frames.size() - failed << " of " << frames.size() << " frames into " << FLAGS_out << " (" << rect.size.width
            << "x" << rect.size.height << ", " << (frames.size() - failed) / seconds << " frames/s with reading and writing, " << workers
            << " workers)\n";
  if (check) {
    const SceneCheckResult r = check->Finish();
    WriteFileAtomically((out / "scene_check.md").string(), r.Markdown());
    std::cout << r.Summary() << (sigma_note.empty() ? "" : " (" + sigma_note + (perturbed.empty() ? ": judged by the data's scatter alone)" : ")"))
              << "\nwrote " << (out / "scene_check.md").string() << "\n";
    if (failed == 0 && FLAGS_strict && !r.consistent) return 5;
  }
  return failed > 0 ? 1 : 0;
}

const CommandRegistrar kRegister({"fuse", "stereo disparity (StereoSGBM) and the depth sensor's, fused in the rectified left view",
                                  "usage: rigcal fuse CALIB FOLDER --out DIR\n\n"
                                  "FOLDER has left/, right/ and depth/ images by stem (a dataset folder does). Writes per stem\n"
                                  "fused_depth/ (16-bit mm), fused_disparity/ (16-bit, 1/16 px), sigma/ (16-bit, 1/1000 px),\n"
                                  "source/ (0 none, 1 stereo, 2 sensor, 3 both, 4 flagged: they disagree beyond --agree_sigmas)\n"
                                  "and side_by_side/ (rectified left, stereo, sensor, fused, source). The scene check (--scene_check,\n"
                                  "on by default) compares stereo and sensor by region and distance against what the data's scatter\n"
                                  "and the sigmas of T_left_ir, the depth shift, the IR camera and the depth model allow: DIR/scene_check.md and its summary line; --strict exits 5 when it fails.",
                                  {"out", "threads", "balance", "fov_scale", "max_step", "fill_holes", "num_disparities", "block_size",
                                   "stereo_sigma_px", "sensor_noise_mm_at_1m", "agree_sigmas", "scene_check", "scene_stereo_floor_px", "scene_block_px",
                                   "strict"},
                                  RunFuse});

}  // namespace
}  // namespace rigcal
