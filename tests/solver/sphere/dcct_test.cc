// DCCT on the sphere target (issue 28): the outline ellipse against the cone's section worked out by
// hand, the ball found in a simulated depth map, and the whole method against the truth of the
// dcct-spheres scenario (the second seed's simulation).
#include "solver/sphere/dcct.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "io/error.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "solver/sphere/sphere_features.h"
#include "solver/sphere/sphere_refine.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

// The ball at (400, 0, 2000), r = 100, f = 500 (tests/residuals/sphere_test.cc): its ellipse spans
// u = 394.725 .. 445.778 on row 240, centre u = 420.2506, and is the cone's conic.
TEST(Dcct, OutlineEllipseIsTheConesSection) {
  const Camera cam = Camera::Make(CameraModelType::kPinhole, 640, 480, 500, 500, 320, 240, {0, 0, 0, 0, 0});
  OutlineEllipse e;
  ASSERT_EQ(FitOutlineEllipse(SphereOutline(cam, Eigen::Vector3d(400, 0, 2000), 100, 60), &e), "");
  EXPECT_NEAR(e.centre.x(), 420.2506, 2e-3);
  EXPECT_NEAR(e.centre.y(), 240.0, 2e-3);
  EXPECT_LT(e.rms_px, 5e-3);  // float points in cv::fitEllipseDirect
  const double k[4] = {500, 500, 320, 240}, c[3] = {400, 0, 2000};
  double E[9];
  SphereImageConic(k, c, 100.0, E);
  Eigen::Matrix3d Eh;
  for (int i = 0; i < 9; ++i) Eh(i / 3, i % 3) = E[i];
  Eh /= Eh.norm();
  EXPECT_LT((e.conic - Eh).norm(), 1e-4) << e.conic << "\n" << Eh;
  // Too few points, points on a line: named.
  EXPECT_NE(FitOutlineEllipse({{1, 1}, {2, 2}, {3, 3}}, &e), "");
  EXPECT_NE(FitOutlineEllipse({{1, 1}, {2, 2}, {3, 3}, {4, 4}, {5, 5}, {6, 6}}, &e), "");
}

// A cap of a known ball (centre (150, -80, 1800), r 120) with 1 mm noise and 30% outliers spread
// 20-100 mm off the surface (within the radius: further in, a point can land near the far side): the
// centre within 0.5 mm, the outliers out.
TEST(Dcct, RansacSphereFitIgnoresThirtyPercentOutliers) {
  std::mt19937_64 g(5);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  const Eigen::Vector3d c(150, -80, 1800);
  std::vector<Eigen::Vector3d> pts;
  int outliers = 0;
  for (int i = 0; i < 1000; ++i) {
    const double t = std::acos(1 - u(g) * 0.5), p = 2 * M_PI * u(g);  // within 60 deg of -z (the near cap)
    const Eigen::Vector3d d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), -std::cos(t));
    double off = n(g);
    if (u(g) < 0.3) off = (u(g) < 0.5 ? -1 : 1) * (20 + 80 * u(g)), ++outliers;
    pts.push_back(c + (120 + off) * d);
  }
  SphereFit fit;
  std::vector<int> in;
  ASSERT_TRUE(FitSphereRansac(pts, 120, 1, &fit, &in));
  EXPECT_LT((fit.centre - c).norm(), 0.5);
  EXPECT_NEAR(static_cast<double>(in.size()), 1000.0 - outliers, 15.0);
  // The plain least-squares fit is dragged by them.
  SphereFit ls;
  ASSERT_TRUE(FitSphere(pts, 120, &ls));
  EXPECT_GT((ls.centre - c).norm(), 5.0);
}

TEST(Dcct, FindsTheBallInTheDepthMap) {
  const Scenario sc = ReadScenario(test::ScenarioPath("dcct-spheres"));
  const SimulatedDataset sim = Simulate(sc, 5);
  ASSERT_EQ(sim.sphere_stems.size(), 64u);
  const Camera& ir = sim.truth.cameras.at("ir");
  double worst = 0;
  for (size_t k = 0; k < 8; ++k) {
    const BallInDepth b = FindBallInDepth(sim.images.at("depth").at(sim.sphere_stems[k]), sim.spec.depth, ir, 120.0);
    ASSERT_EQ(b.problem, "") << sim.sphere_stems[k];
    const Eigen::Vector3d truth = ApplyTransform(sim.truth.CameraFromLeft("ir"), sim.sphere_centres[k]);
    worst = std::max(worst, (b.fit.centre - truth).norm());
    EXPECT_GT(b.pixels.size(), 1000u);
  }
  // 1 mm depth noise over thousands of points: the centre to a fraction of a millimetre.
  EXPECT_LT(worst, 1.0);
  // An empty map and a flat wall: no ball, and said so.
  cv::Mat1w none(480, 640, uint16_t(0)), wall(480, 640, uint16_t(2000));
  EXPECT_NE(FindBallInDepth(none, sim.spec.depth, ir, 120.0).problem, "");
  EXPECT_NE(FindBallInDepth(wall, sim.spec.depth, ir, 120.0).problem, "");
}

// Tolerances: the 50 realizations of datasets/studies/dcct-spheres.yaml (docs/spheres.md) put the
// errors' mean + 3 sigma at 1.46 mm, 0.047 deg (roll), 0.77 px (fu) and 2.8 px (u0); these are a
// little wider. A centre fit with the wrong sign of the ellipse-centre correction, conics compared
// in the image's normalised pixels, or a depth camera that does not move from its start (576 px)
// each fail one of them.
TEST(Dcct, RecoversTheRigOfTheSecondSeedsSimulation) {
  const Scenario sc = ReadScenario(test::ScenarioPath("dcct-spheres"));
  const SimulatedDataset sim = Simulate(sc, 1);
  CalibrationInput in = InputFromSimulation(sim);
  ASSERT_EQ(in.sphere_depth.size(), 64u);
  ASSERT_EQ(in.board_depth.size(), 0u);
  const DcctResult r = RunDcct(in);
  std::cout << r.log;
  EXPECT_EQ(r.frames.size(), 64u);
  EXPECT_TRUE(r.problems.empty());
  const Eigen::Matrix4d& T = *sim.truth.T_left_ir;
  const double t_err = (r.calib.T_left_ir->topRightCorner<3, 1>() - T.topRightCorner<3, 1>()).norm();
  const double rot_err = RotationDifferenceDeg(*r.calib.T_left_ir, T);
  const double t0_err = (r.closed_form.T_left_ir->topRightCorner<3, 1>() - T.topRightCorner<3, 1>()).norm();
  const Camera& d = r.calib.cameras.at("ir");
  const Camera& dt = sim.truth.cameras.at("ir");
  const Camera& c = r.calib.cameras.at("left");
  const Camera& ct = sim.truth.cameras.at("left");
  std::cout << "t " << t_err << " mm (closed form " << t0_err << "), rot " << rot_err << " deg, depth f " << d.fx() - dt.fx() << ", "
            << d.fy() - dt.fy() << " c " << d.cx() - dt.cx() << ", " << d.cy() - dt.cy() << "; colour f " << c.fx() - ct.fx() << ", "
            << c.fy() - ct.fy() << " c " << c.cx() - ct.cx() << ", " << c.cy() - ct.cy() << "\n";
  EXPECT_LT(t_err, 2.0);
  EXPECT_LT(rot_err, 0.1);
  EXPECT_NEAR(d.fx(), dt.fx(), 1.0);
  EXPECT_NEAR(d.fy(), dt.fy(), 1.0);
  EXPECT_NEAR(d.cx(), dt.cx(), 4.0);
  EXPECT_NEAR(d.cy(), dt.cy(), 4.0);
  EXPECT_NEAR(c.fx(), ct.fx(), 1.0);
  EXPECT_NEAR(c.fy(), ct.fy(), 1.0);
  EXPECT_NEAR(c.cx(), ct.cx(), 4.0);
  EXPECT_NEAR(c.cy(), ct.cy(), 4.0);
  EXPECT_LT(r.centre_rms_px, 0.5);
}

// A frame whose ball is not found (an empty depth map, an outline of three points) is named and
// left out; the rest still calibrate. No sphere target at all is an error naming the input.
TEST(Dcct, AFrameWithoutTheBallIsNamedAndSkipped) {
  const Scenario sc = ReadScenario(test::ScenarioPath("dcct-spheres"));
  const SimulatedDataset sim = Simulate(sc, 2);
  CalibrationInput in = InputFromSimulation(sim);
  in.sphere_depth[3].second.setTo(0);
  for (auto& s : in.spheres)
    if (s.stem == in.sphere_depth[7].first) s.points.resize(3);
  const DcctResult r = RunDcct(in);
  EXPECT_EQ(r.frames.size(), 62u);
  ASSERT_EQ(r.problems.size(), 2u);
  EXPECT_NE(r.problems[0].find(in.sphere_depth[3].first), std::string::npos) << r.problems[0];
  EXPECT_NE(r.problems[0].find("depth/"), std::string::npos);
  EXPECT_NE(r.problems[1].find("left/" + in.sphere_depth[7].first), std::string::npos) << r.problems[1];
  EXPECT_LT((r.calib.T_left_ir->topRightCorner<3, 1>() - sim.truth.T_left_ir->topRightCorner<3, 1>()).norm(), 2.0);
  CalibrationInput none = in;
  none.spec.sphere_radius_mm = 0;
  EXPECT_THROW(RunDcct(none), Error);
  CalibrationInput few = in;
  few.sphere_depth.resize(5);
  try {
    RunDcct(few);
    ADD_FAILURE() << "five frames calibrated";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 6"), std::string::npos) << e.what();
  }
}

// rigcal's refinement on the same balls: every intrinsic and T_left_ir's translation within 3.5 of
// its reported sigmas, the depth camera's principal point far closer than DCCT's (whose u0, v0 the
// ellipses alone decide: docs/spheres.md), and the noise it estimates the simulation's (0.5 px on the
// outline; 1 mm on the depth plus the 1 mm quantisation's 0.29). Caught: grazing rays chosen by
// their measured depth (this seed's depth fy 4 sigmas off), the outline residual as angle x fx (noise 0.46 px).
TEST(SphereRefine, ImprovesOnDcctWithSigmasThatHold) {
  const Scenario sc = ReadScenario(test::ScenarioPath("dcct-spheres"));
  const SimulatedDataset sim = Simulate(sc, 1);
  const CalibrationInput in = InputFromSimulation(sim);
  const DcctResult d = RunDcct(in);
  const SphereRefineResult r = RefineOnSpheres(in, d);
  std::cout << r.log;
  EXPECT_NEAR(r.outline_sigma_px, 0.5, 0.03);
  EXPECT_NEAR(r.depth_sigma, std::hypot(1.0, 1.0 / std::sqrt(12.0)), 0.05);
  for (const std::string cam : {"left", "ir"}) {
    const Camera& e = r.calib.cameras.at(cam);
    const Camera& t = sim.truth.cameras.at(cam);
    const Uncertainty& u = r.calib.uncertainty.at(cam);
    for (int k = 0; k < 4; ++k) {
      ASSERT_GT(u.stddev[k], 0.0) << cam << " " << u.names[k];
      EXPECT_LT(std::abs(e.params[k] - t.params[k]), 3.5 * u.stddev[k]) << cam << " " << u.names[k];
    }
  }
  const Eigen::Vector3d dt = InverseTransform(*r.calib.T_left_ir).topRightCorner<3, 1>() -
                             InverseTransform(*sim.truth.T_left_ir).topRightCorner<3, 1>();
  const Uncertainty& ut = r.calib.uncertainty.at("T_left_ir");
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(dt(k)), 3.5 * ut.stddev[k]) << ut.names[k];
  const Camera& de = d.calib.cameras.at("ir");
  const Camera& re = r.calib.cameras.at("ir");
  const Camera& tr = sim.truth.cameras.at("ir");
  EXPECT_LT(std::abs(re.cx() - tr.cx()), 0.4);
  EXPECT_LT(std::abs(re.cy() - tr.cy()), 0.4);
  EXPECT_LT(std::abs(re.cx() - tr.cx()), std::abs(de.cx() - tr.cx()));
}

// The second seed's real experiment as a simulation (basketball: one ball at 50 positions 1-4 m away,
// a Kinect v1 with raw disparity, Herrera's distortion, a colour lens of k1 0.19; image level, seed 1):
// the ball found in at least 48 of 50 colour images and depth maps, the depth camera's f within 2 px
// and T_left_ir's translation within 2 mm (the target; `rigcal compare` on the folder: 1.10,
// 1.15 px and 0.50 mm; seeds 1-5 in docs/spheres.md), the colour camera's f within 2 px (0.44, 0.28),
// the conversion at 2 m within 1%. Caught: the colour lens held (depth fx 20.9 px off), the depth lens
// held (2.69 mm), the conversion held at the disparity start (1.5% at 2 m).
TEST(SphereRefine, CalibratesAKinectFromABasketballInRawDisparity) {
  const Scenario sc = ReadScenario(test::ScenarioPath("basketball"));
  const SimulatedDataset sim = Simulate(sc, 1);
  const CalibrationInput in = InputFromSimulation(sim);
  int outlines = 0;
  for (const auto& s : in.spheres) outlines += s.camera == "left";
  EXPECT_GE(outlines, 48);
  const DcctResult d = RunDcct(in);
  std::cout << d.log;
  EXPECT_GE(d.frames.size(), 48u);
  const SphereRefineResult r = RefineOnSpheres(in, d);
  std::cout << r.log;
  for (const std::string cam : {"left", "ir"}) {
    const Camera& e = r.calib.cameras.at(cam);
    const Camera& t = sim.truth.cameras.at(cam);
    EXPECT_NEAR(e.fx(), t.fx(), 2.0) << cam;
    EXPECT_NEAR(e.fy(), t.fy(), 2.0) << cam;
  }
  const double t_err = (r.calib.T_left_ir->topRightCorner<3, 1>() - sim.truth.T_left_ir->topRightCorner<3, 1>()).norm();
  EXPECT_LT(t_err, 2.0);
  const DepthCorrector got = r.calib.depth->Corrector(), truth(sim.truth.depth->Model(), DepthEncoding::kKinectDisparity, sim.truth.depth->params);
  double m = 0, z = 0;
  ASSERT_TRUE(truth.Measured(0.0, 2000.0, &m));
  ASSERT_TRUE(got.Corrected(0.0, m, &z));
  EXPECT_NEAR(z, 2000.0, 20.0);
  EXPECT_NEAR(r.depth_sigma, 0.7, 0.1);  // disparity units, the scenario's noise
  // The conversion's sigmas in the board joint's block: a1 held (0, as a held intrinsic), c0 and c1 solved.
  ASSERT_TRUE(r.calib.uncertainty.count("depth_model"));
  const Uncertainty& um = r.calib.uncertainty.at("depth_model");
  ASSERT_EQ(um.names, (std::vector<std::string>{"a1", "c0", "c1"}));
  EXPECT_EQ(um.stddev[0], 0.0);
  EXPECT_TRUE(um.determined);
  EXPECT_GT(um.stddev[1], 0.0);
  EXPECT_GT(um.stddev[2], 0.0);
}

}  // namespace
}  // namespace rigcal
