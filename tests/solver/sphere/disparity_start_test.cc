// The disparity conversion's start from balls alone (solver/sphere/disparity_start.h), on the basketball
// scenario at the observation level: a Kinect v1's raw disparity that Herrera's neutral c0, c1 put 21%
// too far at 2 m.
#include "solver/sphere/disparity_start.h"

#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "io/error.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

double ZOf(const std::vector<double>& params, double z_true_mm, const std::vector<double>& truth) {
  const double d = MmToDisparity(z_true_mm, truth[0], truth[1]);
  return DisparityToMm(d, params[0], params[1]);
}

// Within 6% at 1, 2 and 3 m (the depth camera is held at its start, f 576 px against 585.8: its
// 1.7% is a scale the start cannot see; measured 0.7%, 1.5%, 3.8%), where the neutral conversion is
// 7%, 21% and 42% off. Caught: the neutral conversion kept, a fit that ignores the far balls' sizes.
TEST(DisparityStart, FindsTheConversionFromTheBallsAlone) {
  Scenario sc = ReadScenario(test::ScenarioPath("basketball"));
  sc.level = SimulationLevel::kObservations;
  const SimulatedDataset sim = Simulate(sc, 1);
  const CalibrationInput in = InputFromSimulation(sim);
  ASSERT_EQ(in.sphere_depth.size(), 50u);
  const DepthModel& model = *FindDepthModel("herrera");
  const Camera start = Camera::Make(CameraModelType::kPinhole, 640, 480, 576, 576, 319.5, 239.5, {0, 0, 0, 0, 0});
  const DisparityStart s = StartDisparityModel(in, start, model);
  std::cout << s.log;
  EXPECT_EQ(s.balls, 50);
  EXPECT_NEAR(s.noise, 0.7, 0.1);  // the scenario's disparity noise
  const std::vector<double>& truth = sim.truth.depth->params;
  const std::vector<double> neutral = model.Identity(DepthEncoding::kKinectDisparity);
  for (double z : {1000.0, 2000.0, 3000.0}) {
    EXPECT_NEAR(ZOf(s.params, z, truth) / z, 1.0, 0.06) << z;
    EXPECT_GT(std::abs(ZOf(neutral, z, truth) / z - 1.0), 0.06) << z;  // the start had something to find
  }
}

// Balls in fewer than 5 depth maps, or all at one distance: an error naming the data, no guess.
TEST(DisparityStart, TooFewBallsOrOneDistanceAreRefused) {
  Scenario sc = ReadScenario(test::ScenarioPath("basketball"));
  sc.level = SimulationLevel::kObservations;
  sc.sphere_frames.count = 8;
  const SimulatedDataset sim = Simulate(sc, 2);
  CalibrationInput in = InputFromSimulation(sim);
  const Camera start = Camera::Make(CameraModelType::kPinhole, 640, 480, 576, 576, 319.5, 239.5, {0, 0, 0, 0, 0});
  const DepthModel& model = *FindDepthModel("herrera");
  CalibrationInput few = in;
  few.sphere_depth.resize(4);
  try {
    StartDisparityModel(few, start, model);
    ADD_FAILURE() << "four balls started a conversion";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(in.source), std::string::npos) << e.what();
  }
  CalibrationInput one = in;
  for (auto& [stem, raw] : one.sphere_depth) raw = in.sphere_depth[0].second.clone();
  try {
    StartDisparityModel(one, start, model);
    ADD_FAILURE() << "one distance started a conversion";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("too few distances"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rigcal
