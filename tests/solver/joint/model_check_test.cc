// The model check (solver/joint/model_check.h) on residuals of known structure: pure noise raises no
// flag; structure put into one region and one frame is flagged where it is.
#include "solver/joint/model_check.h"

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
