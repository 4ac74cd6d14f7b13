// Stereo matching and fusion (solver/apply/fuse.h) against disparities known by construction: a
// random texture seen by a rectified pair, the right image the left one shifted by a known disparity
// per half (a near and a far fronto-parallel plane), and a sensor disparity map of that truth with its
// own noise, with a region made wrong on purpose.
#include "solver/apply/fuse.h"

#include <cmath>
#include <cstring>
#include <iostream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "io/error.h"
#include "io/rectification.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "solver/apply/apply.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

constexpr int kW = 320, kH = 200;
// Truth: 24.25 px in the left half of the image, 12.5 px in the right half.
float TrueDisparity(int x) { return x < kW / 2 ? 24.25f : 12.5f; }

cv::Mat1b Texture(uint32_t seed, int w, int h) {
  cv::Mat1f noise(h, w);
  cv::RNG(seed).fill(noise, cv::RNG::NORMAL, 0, 1);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.2);
  cv::Mat1b out;
  cv::normalize(noise, noise, 30, 220, cv::NORM_MINMAX);
  noise.convertTo(out, CV_8U);
  return out;
}

// The pair: left(x) = scene(x), right(x) = scene(x + d(x)) sampled with sub-pixel interpolation,
// where d is the truth at the left pixel that sees that scene point (piecewise constant: exact away
// from the step).
void Pair(cv::Mat1b* left, cv::Mat1b* right) {
  const cv::Mat1b scene = Texture(7, kW + 64, kH);
  *left = scene(cv::Rect(32, 0, kW, kH)).clone();
  cv::Mat1f mx(kH, kW), my(kH, kW);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) mx(y, x) = 32 + x + TrueDisparity(x), my(y, x) = static_cast<float>(y);
  // A right pixel x sees the scene point the left pixel x + d sees: right(x) = scene(32 + x + d).
  cv::remap(scene, *right, mx, my, cv::INTER_CUBIC);
}

TEST(Fuse, StereoMatchingFindsTheTrueDisparityOnTexture) {
  cv::Mat1b l, r;
  Pair(&l, &r);
  StereoOptions o;
  o.num_disparities = 32;
  const StereoDisparity s = MatchStereo(l, r, o);
  std::vector<double> err;
  for (int y = 10; y < kH - 10; ++y)
    for (int x = 48; x < kW - 10; ++x) {
      if (std::abs(x - kW / 2) < 40) continue;  // the step and the band it occludes
      if (std::isfinite(s.disparity(y, x))) err.push_back(std::abs(s.disparity(y, x) - TrueDisparity(x)));
    }
  ASSERT_GT(err.size(), 0.8 * (kH - 20) * (kW - 58 - 80)) << "SGBM left most textured pixels without a disparity";
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  EXPECT_LT(err[err.size() / 2], 0.3) << "median |error| [px]";
  std::cout << "SGBM: " << err.size() << " pixels judged, median |error| " << err[err.size() / 2] << " px\n";
  // Sigma: the base sigma on texture (this texture's 5x5 blocks have a grey-value spread of about
  // 20 levels, above texture_ref), larger where there is none: a flat patch has no disparity or one
  // at least 5 times less certain.
  std::vector<double> sig;
  for (int y = 10; y < kH - 10; ++y)
    for (int x = 48; x < kW - 10; ++x)
      if (std::isfinite(s.sigma(y, x))) sig.push_back(s.sigma(y, x));
  std::nth_element(sig.begin(), sig.begin() + sig.size() / 2, sig.end());
  EXPECT_GE(sig[sig.size() / 2], o.sigma_px);
  EXPECT_LT(sig[sig.size() / 2], 1.5 * o.sigma_px);
  std::cout << "median sigma " << sig[sig.size() / 2] << " px\n";
  cv::Mat1b flat = l.clone(), flat_r = r.clone();
  flat(cv::Rect(200, 60, 60, 60)).setTo(128);
  flat_r(cv::Rect(200 - 13, 60, 60, 60)).setTo(128);
  const StereoDisparity f = MatchStereo(flat, flat_r, o);
  EXPECT_TRUE(!std::isfinite(f.disparity(90, 230)) || f.sigma(90, 230) > 5 * o.sigma_px) << f.disparity(90, 230) << " +- " << f.sigma(90, 230);
}

TEST(Fuse, FusionBeatsEachSourceAndFlagsWhatWasMadeWrong) {
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0, 1);
  cv::Mat1f st(kH, kW), st_s(kH, kW, 0.3f), se(kH, kW), se_s(kH, kW, 0.5f), truth(kH, kW);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      truth(y, x) = TrueDisparity(x);
      st(y, x) = truth(y, x) + 0.3f * n(rng);
      se(y, x) = truth(y, x) + 0.5f * n(rng);
    }
  // Holes: stereo has nothing in a textureless band, the sensor nothing in a dark patch.
  st(cv::Rect(0, 0, 40, kH)).setTo(NAN);
  se(cv::Rect(100, 150, 60, 50)).setTo(0.0f);
  // Made wrong on purpose: the sensor 6 px off in a block (a specular surface, say).
  const cv::Rect wrong(200, 40, 50, 50);
  se(wrong) += 6.0f;
  const FusedDisparity f = FuseDisparities(st, st_s, se, se_s, FusionOptions());

  double e_f = 0, e_s = 0, e_d = 0;
  int both = 0, covered = 0, either = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const bool s = std::isfinite(st(y, x)), d = se(y, x) > 0, bad = wrong.contains(cv::Point(x, y));
      either += s || d;
      covered += std::isfinite(f.disparity(y, x));
      if (bad && s && d) {
        EXPECT_EQ(f.source(y, x), kFusedFlagged) << x << "," << y;
      }
      if (s && d && !bad) {
        e_f += std::pow(f.disparity(y, x) - truth(y, x), 2), e_s += std::pow(st(y, x) - truth(y, x), 2), e_d += std::pow(se(y, x) - truth(y, x), 2);
        ++both;
      }
      if (!s && d) {
        EXPECT_EQ(f.source(y, x), kFusedSensor);
      }
      if (s && !d) {
        EXPECT_EQ(f.source(y, x), kFusedStereo);
      }
    }
  ASSERT_GT(both, 0);
  const double rf = std::sqrt(e_f / both), rs = std::sqrt(e_s / both), rd = std::sqrt(e_d / both);
  // Inverse-variance weights: 1 / sqrt(1/0.09 + 1/0.25) = 0.257 px expected.
  EXPECT_LT(rf, rs);
  EXPECT_LT(rf, rd);
  EXPECT_NEAR(rf, 0.257, 0.03);
  std::cout << "RMS on " << both << " pixels: fused " << rf << ", stereo " << rs << ", sensor " << rd << " px; flagged " << f.flagged << " (the wrong block "
            << wrong.area() << ")\n";
  EXPECT_EQ(covered, either) << "coverage is the union";
  // Outside the wrong block, the flag is chance: |difference| beyond 3 combined sigmas, 0.27%.
  const double false_flags = static_cast<double>(f.flagged - wrong.area()) / both;
  EXPECT_LT(false_flags, 0.01);
  EXPECT_GE(f.flagged, wrong.area());
  // Where flagged in the wrong block the stereo, the more certain, is kept.
  EXPECT_NEAR(f.disparity(60, 220), st(60, 220), 1e-6);
}

// The chain on `stems` of a simulated dataset against the view truth, frame by frame: fused depth RMS
// within 2% of the better source on the pixels both cover and the sensor sees (`board_only`: on the
// board), coverage the union, a block of the depth map made 10% too far flagged wherever the stereo
// matched texture and the move is more than the two sources can tell apart. Returns the frames judged (at least 1000 such pixels).
int FusedAgainstTruth(const SimulatedDataset& sim, const std::vector<std::string>& stems, bool board_only) {
  const Rectification& rect = *sim.truth_rectification;
  const FusionPipeline pipeline(sim.truth, rect, RegistrationOptions(), StereoOptions(), FusionOptions(), sim.scenario.depth.noise_mm_at_1m);
  const DepthRegistration reg(sim.truth, rect);
  const double fb = rect.FocalPx() * rect.BaselineMm();
  int frames = 0;
  for (const std::string& stem : stems) {
    const cv::Mat1w raw = sim.images.at("depth").at(stem);
    if (!sim.images.at("left").count(stem) || !sim.images.at("right").count(stem)) continue;
    cv::Mat1w bad = raw.clone();
    const cv::Rect wrong(bad.cols / 2 - 40, bad.rows / 2 - 40, 80, 80);
    for (int y = wrong.y; y < wrong.br().y; ++y)
      for (int x = wrong.x; x < wrong.br().x; ++x)
        if (bad(y, x) > 0) bad(y, x) = cv::saturate_cast<uint16_t>(bad(y, x) * 1.1);
    const FusedFrame good = pipeline.Run(sim.images.at("left").at(stem), sim.images.at("right").at(stem), raw);
    const FusedFrame made_bad = pipeline.Run(sim.images.at("left").at(stem), sim.images.at("right").at(stem), bad);
    const StereoDisparity& st = good.stereo;
    const cv::Mat1f& sensor = good.sensor;
    const FusedDisparity &f = good.fused, &fb_bad = made_bad.fused;
    const cv::Mat1f z = reg.Register(raw), z_bad = reg.Register(bad);
    const ViewDepthTruth& vt = sim.view_truth.at("rectified_left").at(stem);
    const cv::Mat1f& truth = vt.depth_mm;
    double ef = 0, es = 0, ed = 0;
    int both = 0, either = 0, covered = 0, made_wrong = 0, flagged_wrong = 0;
    for (int y = 0; y < truth.rows; ++y)
      for (int x = 0; x < truth.cols; ++x) {
        const bool s = std::isfinite(st.disparity(y, x)), d = std::isfinite(sensor(y, x));
        either += s || d, covered += std::isfinite(f.disparity(y, x));
        // Made wrong: registered depth that moved by more than 5% where the stereo matched texture
        // (sigma at most 0.5 px) and agreed with the right depth, by more than the two can tell
        // apart (3 combined sigmas beyond their disagreement before: 10% at 3.5 m is 0.6 px of
        // disparity, below what a 0.5 px stereo sigma resolves; on the boards at 0.5-2 m 2.5-5 px).
        if (s && z(y, x) > 0 && z_bad(y, x) > 1.05 * z(y, x) && st.sigma(y, x) <= 0.5 && std::abs(st.disparity(y, x) - sensor(y, x)) < 1.0) {
          const double moved = fb / z(y, x) - fb / z_bad(y, x), before = std::abs(st.disparity(y, x) - sensor(y, x));
          if (moved > 3 * std::hypot(st.sigma(y, x), made_bad.sensor_sigma(y, x)) + before)
            ++made_wrong, flagged_wrong += fb_bad.source(y, x) == kFusedFlagged;
        }
        // Judged where the depth sensor sees the same point (not across an occlusion).
        if (!(s && d && truth(y, x) > 0 && (!board_only || vt.surface_id(y, x) == 1) && vt.seen_by_depth(y, x))) continue;
        ef += std::pow(fb / f.disparity(y, x) - truth(y, x), 2), es += std::pow(fb / st.disparity(y, x) - truth(y, x), 2),
            ed += std::pow(fb / sensor(y, x) - truth(y, x), 2);
        ++both;
      }
    if (both < 1000) continue;  // the surfaces barely in the rectified view
    ++frames;
    const double rf = std::sqrt(ef / both), rs = std::sqrt(es / both), rd = std::sqrt(ed / both);
    std::cout << stem << ": " << both << " px both, depth RMS fused " << rf << ", stereo " << rs << ", sensor " << rd << " mm; "
              << flagged_wrong << " of " << made_wrong << " made-wrong pixels flagged\n";
    EXPECT_LE(rf, 1.02 * std::min(rs, rd)) << stem;
    EXPECT_EQ(covered, either) << stem;
    if (made_wrong > 0) {
      EXPECT_GE(flagged_wrong, 0.98 * made_wrong) << stem;
    }
  }
  return frames;
}

// The whole chain on the paper's rig with its true calibration (image level: the fisheye pair's
// board images rectified and matched, the depth map registered), against the true depth the
// rectified left camera sees (the simulator's view truth). On the board pixels both cover and the
// depth sensor sees (not across an occlusion), the fused depth is at least as good as the better source (within 2%: the sensor, 0.8 mm at
// 1 m, outweighs the stereo's 0.25 px there), coverage is the union; a block of the depth map made
// 10% too far on purpose is flagged wherever the stereo matched texture.
TEST(Fuse, OnTheDefaultRigNoWorseThanEitherAndFlagsWhatWasMadeWrong) {
  Scenario sc = ReadScenario(test::ScenarioPath("default"));
  sc.level = SimulationLevel::kImage;
  sc.board_frames.count = 4;
  sc.wall_frames.count = 0;
  SimulateOptions so;
  so.view_truth = true;
  const SimulatedDataset sim = Simulate(sc, 5, so);
  EXPECT_GE(FusedAgainstTruth(sim, sim.board_stems, true), 2) << "too few frames where stereo and sensor both see the board";
}

// fusion-default: ordinary scenes (floor, walls, panels at 0.5-4 m, some dark) on the paper's rig.
TEST(Fuse, OnFusionDefaultScenesNoWorseThanEitherAndFlagsWhatWasMadeWrong) {
  Scenario sc = ReadScenario(test::ScenarioPath("fusion-default"));
  sc.scene_frames.count = 4;
  SimulateOptions so;
  so.view_truth = true;
  const SimulatedDataset sim = Simulate(sc, 3, so);
  EXPECT_EQ(FusedAgainstTruth(sim, sim.scene_stems, false), 4);
}

bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && a.isContinuous() && b.isContinuous() &&
         std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

// The streaming form (a workspace and an output kept from frame to frame, as `rigcal fuse`'s workers
// keep them) gives byte for byte what the one-shot form gives, counts included, and allocates no map
// after the first frame: each map's memory stays where it was while the first frame's headers hold
// it (a map made anew would have to land elsewhere).
TEST(Fuse, StreamingRunReusesItsBuffersAndAgreesWithTheOneShotRun) {
  Scenario sc = ReadScenario(test::ScenarioPath("default"));
  sc.level = SimulationLevel::kImage;
  sc.board_frames.count = 3;
  sc.wall_frames.count = 0;
  const SimulatedDataset sim = Simulate(sc, 2);
  const FusionPipeline pipeline(sim.truth, ComputeRectification(sim.truth), RegistrationOptions(), StereoOptions(), FusionOptions(), 0.0);
  FusionWorkspace w;
  FusedFrame out;
  auto maps = [&] {
    return std::vector<cv::Mat>{out.left_rect, out.right_rect, out.stereo.disparity, out.stereo.sigma, out.sensor, out.sensor_sigma,
                                out.fused.disparity, out.fused.sigma, out.fused.source, w.stereo.disp16, w.stereo.values, w.stereo.squares,
                                w.stereo.mean, w.stereo.mean2, w.corrected, w.registered};
  };
  std::vector<cv::Mat> first;
  const double* scratch = nullptr;
  int frames = 0;
  for (const auto& [stem, raw] : sim.images.at("depth")) {
    const cv::Mat &l = sim.images.at("left").at(stem), &r = sim.images.at("right").at(stem);
    pipeline.Run(l, r, raw, &w, &out);
    const FusedFrame once = pipeline.Run(l, r, raw);
    EXPECT_TRUE(SameBytes(out.fused.disparity, once.fused.disparity)) << stem;
    EXPECT_TRUE(SameBytes(out.fused.sigma, once.fused.sigma)) << stem;
    EXPECT_TRUE(SameBytes(out.fused.source, once.fused.source)) << stem;
    EXPECT_TRUE(SameBytes(out.stereo.sigma, once.stereo.sigma)) << stem;
    EXPECT_EQ(out.fused.both, once.fused.both) << stem;
    EXPECT_EQ(out.fused.flagged, once.fused.flagged) << stem;
    EXPECT_EQ(out.fused.stereo_only, once.fused.stereo_only) << stem;
    EXPECT_EQ(out.fused.sensor_only, once.fused.sensor_only) << stem;
    EXPECT_EQ(out.sensor_noise_mm_at_1m, once.sensor_noise_mm_at_1m) << stem;
    EXPECT_GT(out.fused.both, 1000) << stem;
    if (frames++ == 0) {
      first = maps();
      scratch = w.noise_scratch.data();
      continue;
    }
    const std::vector<cv::Mat> now = maps();
    for (size_t k = 0; k < now.size(); ++k) EXPECT_EQ(now[k].data, first[k].data) << "map " << k << " made anew for " << stem;
    EXPECT_EQ(w.noise_scratch.data(), scratch) << stem;
  }
  EXPECT_EQ(frames, 3);
}

// A tilted plane at 0.8-2.6 m with noise 0.8 mm (Z / 1 m)^2, and a step: the estimate finds 0.8.
TEST(Fuse, DepthNoiseFromTheMapItself) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  cv::Mat1f z(240, 320);
  for (int y = 0; y < z.rows; ++y)
    for (int x = 0; x < z.cols; ++x) {
      const double truth = (x < 200 ? 800.0 + 6.0 * x : 2500.0) + 2.0 * y;
      const double m = truth / 1000.0;
      z(y, x) = static_cast<float>(truth + 0.8 * m * m * n(rng));
    }
  z(cv::Rect(10, 10, 30, 30)).setTo(0.0f);  // a hole
  const double est = DepthNoiseAt1m(z);
  std::cout << "noise at 1 m estimated " << est << " mm (truth 0.8)\n";
  EXPECT_NEAR(est, 0.8, 0.04);
  EXPECT_TRUE(std::isnan(DepthNoiseAt1m(cv::Mat1f(5, 5, 0.0f))));
  // Rounded to whole mm at 0.5-0.7 m, where the noise (0.2-0.4 mm) is below the unit: with its
  // rounding (1/12 mm^2) the pixels' error is 0.35-0.49 mm, 1.0-1.4 mm at 1 m; a MAD gave 0 here.
  cv::Mat1f q(240, 320);
  for (int y = 0; y < q.rows; ++y)
    for (int x = 0; x < q.cols; ++x) {
      const double truth = 500.0 + 0.6 * x + 0.13 * y, m = truth / 1000.0;
      q(y, x) = static_cast<float>(std::round(truth + 0.8 * m * m * n(rng)));
    }
  const double quantised = DepthNoiseAt1m(q);
  std::cout << "quantised to 1 mm: " << quantised << " mm at 1 m\n";
  EXPECT_GT(quantised, 0.9);
  EXPECT_LT(quantised, 1.5);
}

TEST(Fuse, SensorDisparityFollowsTheNoiseModel) {
  cv::Mat1f z(2, 2, 0.0f);
  z(0, 0) = 1000, z(0, 1) = 2000;
  cv::Mat1f sigma;
  // f = 500 px, B = 100 mm: d = 50 px at 1 m, 25 at 2 m; sigma_Z = 2 mm (Z/1m)^2 -> sigma_d = f B 2 / 1e6 = 0.1 px.
  const cv::Mat1f d = SensorDisparity(z, 500, 100, 2.0, &sigma);
  EXPECT_FLOAT_EQ(d(0, 0), 50.0f);
  EXPECT_FLOAT_EQ(d(0, 1), 25.0f);
  EXPECT_FLOAT_EQ(sigma(0, 0), 0.1f);
  EXPECT_FLOAT_EQ(sigma(0, 1), 0.1f);
  EXPECT_TRUE(std::isnan(d(1, 0)));
  EXPECT_TRUE(std::isnan(sigma(1, 1)));
}

TEST(Fuse, BadInputIsRefused) {
  const cv::Mat1b a(10, 20, uchar(0)), b(10, 21, uchar(0));
  EXPECT_THROW(MatchStereo(a, b, StereoOptions()), Error);
  StereoOptions o;
  o.num_disparities = 20;
  EXPECT_THROW(MatchStereo(a, a, o), Error);
  const cv::Mat1f m(4, 4, 1.0f), n(4, 5, 1.0f);
  EXPECT_THROW(FuseDisparities(m, m, n, n, FusionOptions()), Error);
  cv::Mat1f s;
  EXPECT_THROW(SensorDisparity(m, 0, 100, 1, &s), Error);
}

}  // namespace
}  // namespace rigcal
