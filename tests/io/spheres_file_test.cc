// The sphere target's files (docs/spheres.md): spheres.yaml written and read back, the dataset's
// `sphere` key, and bad input named (a malformed observation skipped, spheres.yaml missing with no
// images to find the ball in, a sphere without depth or with a negative radius).
#include "io/spheres_file.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "io/calibration_input.h"
#include "io/dataset.h"
#include "io/error.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

TEST(SpheresFile, RoundTripAndMalformedObservationsSkipped) {
  test::TempDir dir;
  const std::vector<SphereObservation> obs = {
      {"left", "s000", {{1.5, 2}, {3, 4}, {5, 6.25}, {7, 8}, {9, 10}}},
      {"ir", "s001", {{10, 20}, {30, 40}, {50, 60}, {70, 80}, {90, 100}, {110, 120}}}};
  WriteSpheres(dir / "spheres.yaml", obs);
  std::vector<std::string> problems;
  const auto back = ReadSpheres(dir / "spheres.yaml", {"left", "ir"}, &problems);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(problems.empty());
  EXPECT_EQ(back[1].stem, "s001");
  EXPECT_EQ(back[1].points.size(), 6u);
  EXPECT_DOUBLE_EQ(back[0].points[2].y(), 6.25);
  // A camera not in the rig, four points only: each skipped and named; the rest kept.
  const auto some = ReadSpheres(dir / "spheres.yaml", {"left"}, &problems);
  EXPECT_EQ(some.size(), 1u);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("camera 'ir'"), std::string::npos) << problems[0];
  WriteSpheres(dir / "few.yaml", {{"left", "s002", {{1, 2}, {3, 4}, {5, 6}, {7, 8}}}});
  problems.clear();
  EXPECT_TRUE(ReadSpheres(dir / "few.yaml", {"left"}, &problems).empty());
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("N >= 5"), std::string::npos) << problems[0];
  test::WriteText(dir / "broken.yaml", "%YAML:1.0\n---\nobservations: [ { camera: left, stem: s0, points: [ 1, 2 ");
  EXPECT_THROW(ReadSpheres(dir / "broken.yaml", {"left"}, &problems), Error);
}

TEST(SpheresFile, SimulatedSphereDatasetLoadsItsBallFramesApart) {
  test::TempDir dir;
  const Scenario sc = ReadScenario(test::ScenarioPath("dcct-spheres"));
  const SimulatedDataset sim = Simulate(sc, 4);
  WriteSimulatedDataset(sim, dir / "ds");
  const Dataset ds = LoadDataset(dir / "ds");
  EXPECT_DOUBLE_EQ(ds.spec.sphere_radius_mm, 120.0);
  EXPECT_EQ(ds.spheres.size(), 64u);  // the colour camera's outlines (no IR images)
  const CalibrationInput in = InputFromDataset(ds);
  EXPECT_EQ(in.sphere_depth.size(), 64u);
  EXPECT_TRUE(in.board_depth.empty());
  // Without spheres.yaml the declared target has no outlines: an error naming the file.
  std::filesystem::remove(dir / "ds/spheres.yaml");
  try {
    LoadDataset(dir / "ds");
    ADD_FAILURE() << "loaded without spheres.yaml";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("spheres.yaml"), std::string::npos) << e.what();
  }
}

TEST(SpheresFile, BadSphereDeclarationsAreNamed) {
  test::TempDir dir;
  const std::string head = "%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 30. }\ncameras: { left: { model: pinhole } }\n";
  test::WriteText(dir / "a.yaml", head + "sphere: { radius_mm: 120. }\n");
  EXPECT_THROW(ReadDatasetSpec(dir / "a.yaml"), Error);  // no depth
  test::WriteText(dir / "b.yaml", head + "sphere: { radius_mm: -3. }\n");
  EXPECT_THROW(ReadDatasetSpec(dir / "b.yaml"), Error);
}

}  // namespace
}  // namespace rigcal
