// The staged depth steps one by one (solver/staged/staged_depth.h) on walls made by hand: a
// distortion-free IR camera facing three flat walls whose measured depth carries a known pattern,
// Z_D = Z - g(Z) P(u, v), so that the paper's correction Z' = Z_D + f(Z_D) D(u, v) must give back
// f D = g P (the product is what the data determine, docs/conventions.md).
#include "solver/staged/staged_depth.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/depth_rays.h"

namespace rigcal {
namespace {

// A checkerboard of 4 px cells, +1 / -1: no mean and no tilt over the image, so a plane fit does not
// absorb any of it.
double Pattern(int u, int v) { return ((u / 4 + v / 4) % 2 == 0) ? 1.0 : -1.0; }
// g(Z) in mm for Z in mm: 0.5 mm at 1 m growing to 2.5 mm at 3 m.
double G(double z_mm) { return -0.5 + 1.0 * (z_mm / 1000.0); }

constexpr double kUnitMm = 0.05;  // raw units, fine enough that rounding stays below 0.03 mm

// A distortion-free 96x72 IR camera, small enough for every pixel of every wall to be fitted.
Camera SmallIr() { return Camera::Make(CameraModelType::kPinhole, 96, 72, 80, 80, 47.5, 35.5, {0, 0, 0, 0, 0}); }

CalibrationInput WallsInput(const Camera& ir, const std::vector<double>& distances_mm) {
  CalibrationInput in;
  in.spec.has_depth = true;
  in.spec.depth.unit_mm = kUnitMm;
  for (size_t k = 0; k < distances_mm.size(); ++k) {
    cv::Mat1w raw(ir.height, ir.width);
    for (int v = 0; v < ir.height; ++v)
      for (int u = 0; u < ir.width; ++u) {
        const double z = distances_mm[k];  // a fronto-parallel wall: Z is the same along every ray
        raw(v, u) = static_cast<uint16_t>(std::lround((z - G(z) * Pattern(u, v)) / kUnitMm));
      }
    in.wall_depth.emplace_back("w" + std::to_string(k), raw);
  }
  return in;
}

TEST(StagedDepth, WallsGiveTheirPlaneAndStd) {
  const Camera ir = SmallIr();
  const CalibrationInput in = WallsInput(ir, {1000, 2000, 3000});
  const cv::Mat3d rays = DepthRayMap(ir, cv::Size(ir.width, ir.height), 0.0, 0.0);
  StagedOptions o;
  o.wall_grid_px = 1;
  StagedDepth out;
  std::vector<std::string> log;
  const std::vector<WallFit> fits = FitWalls(in, rays, o, &out, &log);
  ASSERT_EQ(fits.size(), 3u);
  ASSERT_EQ(out.walls.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    const double z = 1000.0 * (k + 1);
    EXPECT_TRUE(fits[k].ok);
    // The pattern has no mean: the plane lies at the wall, and the std is g(Z) (every residual +-g).
    EXPECT_NEAR(out.walls[k].distance_mm, z, 0.05) << k;
    EXPECT_NEAR(out.walls[k].std_before_mm, G(z), 0.02) << k;
    EXPECT_EQ(out.walls[k].points, ir.width * ir.height);
  }
}

TEST(StagedDepth, DistortionFromWallsGivesThePatternBack) {
  const Camera ir = SmallIr();
  const CalibrationInput in = WallsInput(ir, {1000, 2000, 3000});
  const cv::Mat3d rays = DepthRayMap(ir, cv::Size(ir.width, ir.height), 0.0, 0.0);
  StagedOptions o;
  o.wall_grid_px = 1;
  StagedDepth out;
  std::vector<std::string> log;
  const std::vector<WallFit> fits = FitWalls(in, rays, o, &out, &log);
  DepthCalibration depth;
  EstimateDistortion(in, fits, rays, o, &depth, &out, &log);
  ASSERT_TRUE(out.distortion_estimated);
  ASSERT_EQ(depth.params.size(), 3u);
  EXPECT_DOUBLE_EQ(out.d_coverage, 1.0);
  // The gauge: D of RMS 1 (a +-1 pattern keeps |D| = 1 everywhere).
  double worst = 0;
  for (double z : {1000.0, 2000.0, 3000.0}) {
    const double f = depth.params[0] + z * (depth.params[1] + z * depth.params[2]);
    for (int v = 0; v < ir.height; ++v)
      for (int u = 0; u < ir.width; ++u) worst = std::max(worst, std::abs(f * depth.D(u, v) - G(z) * Pattern(u, v)));
  }
  // f is evaluated at the measured Z_D (within g of Z) in Eq. 11: measured 0.003 mm; a D with the
  // pattern's sign flipped would be 2 g off (1-5 mm), a W fitted to the distances wrong by 10% 0.25 mm.
  EXPECT_LT(worst, 0.03);
  for (const WallDepthStat& w : out.walls) {
    EXPECT_LT(w.std_after_mm, 0.05) << w.stem;
    EXPECT_GT(w.std_before_mm, 0.4) << w.stem;
  }
}

// depth.invalid (docs/conventions.md): a millimetre sensor that writes 65535 for "no return". The
// staged steps had tested raw == 0 and took 65535 for a point 3.3 m away: a 10x10 block of it moved
// the 1 m wall's plane and std and counted as points. Now the block is left out and the figures are
// those of the rest of the wall.
TEST(StagedDepth, TheDatasetsInvalidValueIsNoMeasurement) {
  const Camera ir = SmallIr();
  CalibrationInput in = WallsInput(ir, {1000, 2000, 3000});
  in.spec.depth.invalid = 65535;
  for (auto& [stem, raw] : in.wall_depth) raw(cv::Rect(0, 0, 10, 10)).setTo(65535);
  const cv::Mat3d rays = DepthRayMap(ir, cv::Size(ir.width, ir.height), 0.0, 0.0);
  StagedOptions o;
  o.wall_grid_px = 1;
  StagedDepth out;
  std::vector<std::string> log;
  const std::vector<WallFit> fits = FitWalls(in, rays, o, &out, &log);
  ASSERT_EQ(out.walls.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    const double z = 1000.0 * (k + 1);
    EXPECT_EQ(out.walls[k].points, ir.width * ir.height - 100) << k;
    EXPECT_NEAR(out.walls[k].distance_mm, z, 0.05) << k;
    EXPECT_NEAR(out.walls[k].std_before_mm, G(z), 0.02) << k;
  }
  DepthCalibration depth;
  EstimateDistortion(in, fits, rays, o, &depth, &out, &log);
  ASSERT_TRUE(out.distortion_estimated);
  // f D gives the pattern back outside the block, as without it (StagedDepth.DistortionFromWalls...).
  const double z = 2000.0, f = depth.params[0] + depth.params[1] * z + depth.params[2] * z * z;
  double worst = 0;
  for (int v = 10; v < ir.height; ++v)
    for (int u = 10; u < ir.width; ++u) worst = std::max(worst, std::abs(f * depth.D(u, v) - G(z) * Pattern(u, v)));
  EXPECT_LT(worst, 0.05);
}

TEST(StagedDepth, FewerThanThreeWallsEstimateNoCorrection) {
  const Camera ir = SmallIr();
  const CalibrationInput in = WallsInput(ir, {1000, 2000});
  const cv::Mat3d rays = DepthRayMap(ir, cv::Size(ir.width, ir.height), 0.0, 0.0);
  StagedOptions o;
  StagedDepth out;
  std::vector<std::string> log;
  const std::vector<WallFit> fits = FitWalls(in, rays, o, &out, &log);
  DepthCalibration depth;
  EstimateDistortion(in, fits, rays, o, &depth, &out, &log);
  EXPECT_FALSE(out.distortion_estimated);
  EXPECT_EQ(depth.params, (std::vector<double>{0, 0, 0}));
  ASSERT_FALSE(log.empty());
  EXPECT_NE(log.back().find("at least 3 are needed"), std::string::npos) << log.back();
}

}  // namespace
}  // namespace rigcal
