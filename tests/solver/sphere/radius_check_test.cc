// The declared ball radius against the depth's own (solver/sphere/radius_check.h), on dcct-spheres
// (depth in mm, 1 mm of noise, the truth's radius 120 mm).
#include "solver/sphere/radius_check.h"

#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "io/scenario.h"
#include "io/simulate.h"
#include "solver/sphere/sphere_refine.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

// Declared right: consistent, within 3 standard errors of 120 mm (measured 119.9 +- 0.1). Declared
// 126 mm: the refinement fits its cameras to the wrong radius (colour fx 16.5 px off), and the check, from
// the depth alone with the depth camera's f and lens free again, still finds 120 (+-1 mm) and says
// INCONSISTENT. Caught: the detection's inliers (gated at the declared radius: 121.0 for 126), the
// refinement's depth lens held in the check (121.0), a check that reads the declared value back.
TEST(RadiusCheck, TheDepthMeasuresTheBallWhateverIsDeclared) {
  const Scenario sc = ReadScenario(test::ScenarioPath("dcct-spheres"));
  const SimulatedDataset sim = Simulate(sc, 1);
  for (double declared : {120.0, 126.0}) {
    CalibrationInput in = InputFromSimulation(sim);
    in.spec.sphere_radius_mm = declared;
    const SphereRefineResult r = CalibrateOnSpheres(in);
    const RadiusCheck& c = r.radius;
    std::cout << c.note << "\n";
    ASSERT_TRUE(c.measured) << c.note;
    EXPECT_EQ(c.balls, 64);
    EXPECT_GT(c.se_mm, 0.0);
    EXPECT_LT(c.se_mm, 0.5);
    EXPECT_NEAR(c.radius_mm, 120.0, std::max(1.0, 3 * c.se_mm)) << declared;
    EXPECT_EQ(c.consistent, declared == 120.0) << c.note;
    EXPECT_EQ(c.note.find("INCONSISTENT") != std::string::npos, declared != 120.0) << c.note;
    if (declared != 120.0) {
      EXPECT_NE(c.note.find("sphere.radius_mm"), std::string::npos) << c.note;
    }
    EXPECT_NE(r.log.find(c.note), std::string::npos);  // in the log that the report carries
  }
}

// Raw disparity: not checked, and said so (the conversion's scale is the radius's).
TEST(RadiusCheck, RawDisparityIsNotCheckedAndSaysWhy) {
  Scenario sc = ReadScenario(test::ScenarioPath("basketball"));
  sc.level = SimulationLevel::kObservations;
  sc.sphere_frames.count = 6;
  const SimulatedDataset sim = Simulate(sc, 1);
  const CalibrationInput in = InputFromSimulation(sim);
  const RadiusCheck c = CheckBallRadius(in, sim.truth, {});
  EXPECT_FALSE(c.measured);
  EXPECT_TRUE(c.consistent);
  EXPECT_NE(c.note.find("not checked (raw disparity"), std::string::npos) << c.note;
}

}  // namespace
}  // namespace rigcal
