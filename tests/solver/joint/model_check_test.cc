// The model check (solver/joint/model_check.h) on residuals of known structure: pure noise raises no
// flag; structure put into one region and one frame is flagged where it is.
#include "solver/joint/model_check.h"

#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace rigcal {
namespace {

std::vector<CheckedResidual> Noise(int n, std::mt19937_64* gen) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<CheckedResidual> r;
  for (int i = 0; i < n; ++i) {
    CheckedResidual c;
    c.type = "depth";
    c.frame = "frame " + std::to_string(i % 10);
    c.where = Eigen::Vector2d(uni(*gen) * 640, uni(*gen) * 480);
    c.image = cv::Size(640, 480);
    c.normalised = normal(*gen);
    c.physical = 2.0 * c.normalised;
    r.push_back(c);
  }
  return r;
}

TEST(ModelCheck, PureNoiseRaisesNoFlag) {
  std::mt19937_64 gen(5);
  const ModelCheck m = CheckResiduals(Noise(50000, &gen));
  EXPECT_TRUE(m.flags.empty()) << m.flags.front().Describe("mm");
  EXPECT_EQ(m.pools, 48 + 10);
}

// A third of the noise added in one region (about 1000 residuals: 10 standard errors) and half the
// noise in one frame: both are flagged, named, with the mean in the physical unit.
TEST(ModelCheck, StructureIsFlaggedWhereItIs) {
  std::mt19937_64 gen(6);
  std::vector<CheckedResidual> r = Noise(50000, &gen);
  for (auto& c : r) {
    if (c.where.x() < 80 && c.where.y() < 80) c.normalised += 0.33, c.physical += 0.66;
    if (c.frame == "frame 3") c.normalised -= 0.5, c.physical -= 1.0;
  }
  const ModelCheck m = CheckResiduals(r);
  bool region = false, frame = false;
  for (const auto& f : m.flags) {
    if (f.where == "region u 0-80, v 0-80") {
      region = true;
      EXPECT_NEAR(f.mean, 0.66 - 0.1, 0.2);  // a tenth of the region is frame 3 (-1.0); SE 0.06
      EXPECT_GT(f.z, 5);
    }
    if (f.where == "frame 3") {
      frame = true;
      EXPECT_NEAR(f.mean, -1.0, 0.1);
      EXPECT_LT(f.z, -5);
    }
  }
  EXPECT_TRUE(region);
  EXPECT_TRUE(frame);
  // Nothing else: the other frames' and regions' pools hold pure noise (the frame-3 offset spreads
  // over every region by 0.05 of the noise, under the 10% floor).
  EXPECT_EQ(m.flags.size(), 2u) << m.flags.back().Describe("mm");
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// The structure's size in the physical unit: a region-wise offset of +-0.5 mm (noise 2 mm per
// residual) reads 0.5 mm whatever the number of residuals, where the dispersion grows with it
// (sqrt(1 + (0.5 / (2 / sqrt(n)))^2) over n per region pool); pure noise reads near zero.
TEST(ModelCheck, StructureSizeIsInThePhysicalUnitWhateverTheResidualCount) {
  for (int n : {20000, 80000}) {
    std::mt19937_64 gen(7);
    std::vector<CheckedResidual> r = Noise(n, &gen);
    const ModelCheck clean = CheckResiduals(r);
    ASSERT_TRUE(clean.structure.count("depth"));
    // Pure noise: each pool's excess is 0 on average with a spread of sqrt(2) SE^2, their mean over 48
    // pools sqrt(2 / 48) SE^2: 3 of that is (0.71 SE)^2.
    const double se = 2.0 / std::sqrt(n / 48.0);
    EXPECT_LT(clean.structure.at("depth"), 0.71 * se) << n;
    for (CheckedResidual& c : r) {
      const int rx = static_cast<int>(c.where.x() * 8 / 640), ry = static_cast<int>(c.where.y() * 6 / 480);
      const double offset = (rx + ry) % 2 == 0 ? 0.5 : -0.5;  // mm
      c.physical += offset;
      c.normalised += offset / 2.0;
    }
    const ModelCheck m = CheckResiduals(r);
    EXPECT_NEAR(m.structure.at("depth"), 0.5, 0.03) << n << " residuals";
    std::cout << n << " residuals: structure " << m.structure.at("depth") << " mm, dispersion " << m.dispersion.at("depth") << "\n";
  }
}

}  // namespace
}  // namespace rigcal
