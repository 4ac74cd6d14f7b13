// The depth models against the contract's equations computed by hand (docs/conventions.md, "Depth"),
// their solve parametrisation against the file's, and their derivatives against central differences.
#include "residuals/depth_model.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace rigcal {
namespace {

const DepthModel& Polynomial() {
  const DepthModel* m = FindDepthModel("polynomial");
  EXPECT_NE(m, nullptr);
  return *m;
}

TEST(DepthModel, RegistryKnowsPolynomialAndRejectsUnknownNames) {
  ASSERT_NE(FindDepthModel("polynomial"), nullptr);
  EXPECT_EQ(DepthModelNames(), (std::vector<std::string>{"polynomial", "herrera", "linear"}));
  EXPECT_EQ(FindDepthModel("quadratic"), nullptr);
  EXPECT_EQ(Polynomial().FileParamNames(DepthEncoding::kDepthMm), (std::vector<std::string>{"W0", "W1", "W2"}));
  EXPECT_EQ(Polynomial().FileParamNames(DepthEncoding::kKinectDisparity),
            (std::vector<std::string>{"W0", "W1", "W2", "c0", "c1"}));
}

// Z' = Z + (W0 + W1 Z + W2 Z^2) D with W = [0.5, 5e-4, 1.3e-6], Z = 1000 mm, D = 0.8:
// f = 0.5 + 0.5 + 1.3 = 2.3 mm, Z' = 1000 + 2.3 * 0.8 = 1001.84 mm (by hand).
TEST(DepthModel, PolynomialCorrectsAsThePaperWrites) {
  const DepthCorrector c(Polynomial(), DepthEncoding::kDepthMm, {0.5, 5e-4, 1.3e-6});
  double z;
  ASSERT_TRUE(c.Corrected(0.8, 1000.0, &z));
  EXPECT_NEAR(z, 1001.84, 1e-9);
  // Z = 3000: f = 0.5 + 1.5 + 11.7 = 13.7; D = -1.5: Z' = 3000 - 20.55 = 2979.45.
  ASSERT_TRUE(c.Corrected(-1.5, 3000.0, &z));
  EXPECT_NEAR(z, 2979.45, 1e-9);
  // The inverse: the raw depth the sensor reports for true depth 1001.84 at D = 0.8 is 1000.
  double m;
  ASSERT_TRUE(c.Measured(0.8, 1001.84, &m));
  EXPECT_NEAR(m, 1000.0, 1e-6);
  ASSERT_TRUE(c.Measured(-1.5, 2979.45, &m));
  EXPECT_NEAR(m, 3000.0, 1e-6);
  // A quadratic with two positive roots: W = [0, 0, -1e-4], D = 1: Z' = Z - 1e-4 Z^2, so 900 comes
  // from Z = 1000 (dZ'/dZ = 0.8) and from Z = 9000 (dZ'/dZ = -0.8); the sensor's is the rising one.
  const DepthCorrector two(Polynomial(), DepthEncoding::kDepthMm, {0, 0, -1e-4});
  ASSERT_TRUE(two.Measured(1.0, 900.0, &m));
  EXPECT_NEAR(m, 1000.0, 1e-6);
  // Z' = Z + 1e-4 Z^2 (W2 = 1e-5, D = 10): 1100 from Z = 1000 (the other root, -11000, is negative).
  const DepthCorrector up(Polynomial(), DepthEncoding::kDepthMm, {0, 0, 1e-5});
  ASSERT_TRUE(up.Measured(10.0, 1100.0, &m));
  EXPECT_NEAR(m, 1000.0, 1e-6);
  // A correction that nearly folds over: W1 = -0.5, dZ'/dZ = 1 - 0.5 D. At D = 1.6 it is 0.2, and
  // Z' = 0.2 Z: 200 from 1000; at D = 1.9 it is 0.05 (below 0.1): no raw depth is given.
  const DepthCorrector steep(Polynomial(), DepthEncoding::kDepthMm, {0, -0.5, 0});
  ASSERT_TRUE(steep.Measured(1.6, 200.0, &m));
  EXPECT_NEAR(m, 1000.0, 1e-6);
  EXPECT_FALSE(steep.Measured(1.9, 50.0, &m));
  // No correction: W = 0.
  const DepthCorrector none(Polynomial(), DepthEncoding::kDepthMm, {0, 0, 0});
  ASSERT_TRUE(none.Corrected(2.0, 1234.5, &z));
  EXPECT_DOUBLE_EQ(z, 1234.5);
}

// Kinect disparity: Z = 1000 / (c1 d + c0) mm. c0 = 3.1, c1 = -0.0029, d = 724:
// c1 d + c0 = 3.1 - 2.0996 = 1.0004, Z = 999.6002 mm (by hand); with W = [1, 0, 0] and D = 2, +2 mm.
TEST(DepthModel, PolynomialOnKinectDisparity) {
  const DepthCorrector c(Polynomial(), DepthEncoding::kKinectDisparity, {0, 0, 0, 3.1, -0.0029});
  double z;
  ASSERT_TRUE(c.Corrected(0.0, 724.0, &z));
  EXPECT_NEAR(z, 1000.0 / 1.0004, 1e-9);
  EXPECT_NEAR(z, 999.6002, 1e-4);
  const DepthCorrector w(Polynomial(), DepthEncoding::kKinectDisparity, {1, 0, 0, 3.1, -0.0029});
  ASSERT_TRUE(w.Corrected(2.0, 724.0, &z));
  EXPECT_NEAR(z, 1000.0 / 1.0004 + 2.0, 1e-9);
  double d;
  ASSERT_TRUE(w.Measured(2.0, 1000.0 / 1.0004 + 2.0, &d));
  EXPECT_NEAR(d, 724.0, 1e-6);
}

// Only f(Z) D is determined: the file parameters of any D scale k describe the same correction.
// Herrera et al.: d_k = d + D exp(a0 - a1 d), Z = 1000 / (c1 d_k + c0) mm. With c0 = 3.1, c1 = -0.0029,
// a = (1.8, 0.0029): d = 724, D = 0.5: exp(1.8 - 2.0996) = 0.741115, d_k = 724.370557,
// c1 d_k + c0 = 0.999325, Z = 1000.675072 mm; d = 600, D = -1.2: d_k = 598.725796, Z = 733.301699 mm
// (by hand, python's math.exp).
TEST(DepthModel, HerreraCorrectsInTheDisparityDomain) {
  const DepthModel* m = FindDepthModel("herrera");
  ASSERT_NE(m, nullptr);
  EXPECT_FALSE(m->Supports(DepthEncoding::kDepthMm));
  EXPECT_TRUE(m->Supports(DepthEncoding::kKinectDisparity));
  EXPECT_EQ(m->FileParamNames(DepthEncoding::kKinectDisparity), (std::vector<std::string>{"c0", "c1", "a0", "a1"}));
  const DepthCorrector c(*m, DepthEncoding::kKinectDisparity, {3.1, -0.0029, 1.8, 0.0029});
  double z, d;
  ASSERT_TRUE(c.Corrected(0.5, 724.0, &z));
  EXPECT_NEAR(z, 1000.6750715947, 1e-7);
  ASSERT_TRUE(c.Corrected(-1.2, 600.0, &z));
  EXPECT_NEAR(z, 733.3016985513, 1e-7);
  // The inverse gives back the raw disparity.
  ASSERT_TRUE(c.Measured(0.5, 1000.6750715947, &d));
  EXPECT_NEAR(d, 724.0, 1e-6);
  ASSERT_TRUE(c.Measured(-1.2, 733.3016985513, &d));
  EXPECT_NEAR(d, 600.0, 1e-6);
  // Without a pattern only c0, c1 act: Z = 1000 / 1.0004 at d = 724.
  ASSERT_TRUE(c.Corrected(0.0, 724.0, &z));
  EXPECT_NEAR(z, 1000.0 / 1.0004, 1e-9);
  // Only D exp(a0) is determined: D x 2 with a0 - ln 2 corrects the same, and the solve form's round
  // trip gives the file parameters back for the scale it was given.
  const DepthCorrector half(*m, DepthEncoding::kKinectDisparity, {3.1, -0.0029, 1.8 - std::log(2.0), 0.0029});
  ASSERT_TRUE(half.Corrected(1.0, 724.0, &z));
  EXPECT_NEAR(z, 1000.6750715947, 1e-7);
  const std::vector<double> file = {3.05, -0.00285, 1.7, 0.0031};
  const DepthGauge g = m->MakeGauge(file, DepthEncoding::kKinectDisparity);
  EXPECT_NEAR(g.d_ref, (1000.0 / 2000.0 - 3.05) / -0.00285, 1e-9);  // the disparity of 2 m
  double s[3], k;
  m->ToSolve(g, file, s, &k);
  EXPECT_NEAR(k, std::exp(1.7 - 0.0031 * g.d_ref), 1e-12);
  const std::vector<double> back = m->FromSolve(g, s, k);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(back[i], file[i], 1e-12 * (1 + std::abs(file[i]))) << i;
  EXPECT_FALSE(m->AllowsNegativeScale());
}

// Zhang & Zhang: Z' = mu Z + eta. mu = 1.02, eta = -5 mm: Z = 1500 -> 1525 mm; on disparity d = 724
// with c0 = 3.1, c1 = -0.0029 and mu = 1, eta = 7.5: 999.60016 + 7.5 = 1007.10016 mm (by hand). mu and
// eta are held on disparity (they trade with c0 and c1), never on millimetres.
TEST(DepthModel, LinearScalesAndOffsets) {
  const DepthModel* m = FindDepthModel("linear");
  ASSERT_NE(m, nullptr);
  EXPECT_FALSE(m->HasPattern());
  const DepthCorrector c(*m, DepthEncoding::kDepthMm, {1.02, -5.0});
  double z, raw;
  ASSERT_TRUE(c.Corrected(3.0, 1500.0, &z));  // D is ignored
  EXPECT_NEAR(z, 1525.0, 1e-9);
  ASSERT_TRUE(c.Measured(3.0, 1525.0, &raw));
  EXPECT_NEAR(raw, 1500.0, 1e-9);
  const DepthCorrector k(*m, DepthEncoding::kKinectDisparity, {1.0, 7.5, 3.1, -0.0029});
  ASSERT_TRUE(k.Corrected(0.0, 724.0, &z));
  EXPECT_NEAR(z, 1007.1001599360, 1e-7);
  ASSERT_TRUE(k.Measured(0.0, 1007.1001599360, &raw));
  EXPECT_NEAR(raw, 724.0, 1e-6);
  EXPECT_EQ(m->AlwaysHeld(DepthEncoding::kKinectDisparity), (std::vector<int>{0, 1}));
  EXPECT_TRUE(m->AlwaysHeld(DepthEncoding::kDepthMm).empty());
}

TEST(DepthModel, SolveParametrisationKeepsTheCorrectionForAnyScale) {
  const DepthModel& m = Polynomial();
  const std::vector<double> W = {0.4, 1.5e-3, 6e-7};
  const DepthGauge g = m.MakeGauge(W, DepthEncoding::kDepthMm);
  double s[2], k;
  m.ToSolve(g, W, s, &k);
  // k = f(Z_ref = 2 m) = 0.4 + 3 + 2.4 = 5.8 mm.
  EXPECT_NEAR(k, 5.8, 1e-12);
  for (double scale : {1.0, 2.5, -3.0}) {
    // D_solve = k D_file: the file parameters for D_file' = D_solve / (k scale) = D_file / scale.
    const std::vector<double> back = m.FromSolve(g, s, k * scale);
    for (double z : {500.0, 1000.0, 2000.0, 3500.0}) {
      const double f_orig = W[0] + W[1] * z + W[2] * z * z;
      const double f_back = back[0] + back[1] * z + back[2] * z * z;
      // f' D' = f D with D' = D / scale, so f' = f scale.
      EXPECT_NEAR(f_back, f_orig * scale, 1e-9 * std::abs(f_orig * scale)) << "scale " << scale << " z " << z;
    }
  }
}

// Every registered model (the polynomial one has closed-form derivatives, the others Jets).
TEST(DepthModel, MeasuredDerivativesMatchCentralDifferences) {
  struct Case {
    const char* model;
    DepthEncoding e;
    std::vector<double> file;
  };
  const std::vector<Case> cases = {{"polynomial", DepthEncoding::kDepthMm, {0.3, 1.2e-3, 8e-7}},
                                   {"polynomial", DepthEncoding::kKinectDisparity, {0.3, 1.2e-3, 8e-7, 3.1, -0.0029}},
                                   {"herrera", DepthEncoding::kKinectDisparity, {3.1, -0.0029, 1.8, 0.0029}},
                                   {"linear", DepthEncoding::kDepthMm, {1.02, -5.0}},
                                   {"linear", DepthEncoding::kKinectDisparity, {1.0, 7.5, 3.1, -0.0029}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.model) + " " + DepthEncodingName(c.e));
    const DepthModel& m = *FindDepthModel(c.model);
    const DepthEncoding e = c.e;
    const std::vector<double>& file = c.file;
    const DepthGauge g = m.MakeGauge(file, e);
    std::vector<double> s(m.NumSolveParams(e));
    double k;
    m.ToSolve(g, file, s.data(), &k);
    const double d = 1.7, z = 2345.0;
    double v, dz, dd, ds[4];
    ASSERT_TRUE(m.Measured(g, s.data(), d, z, &v, &dz, &dd, ds));
    auto at = [&](std::vector<double> sv, double dv, double zv) {
      double out;
      EXPECT_TRUE(m.Measured(g, sv.data(), dv, zv, &out, nullptr, nullptr, nullptr));
      return out;
    };
    EXPECT_NEAR(dz, (at(s, d, z + 1e-3) - at(s, d, z - 1e-3)) / 2e-3, 1e-6 * std::max(1.0, std::abs(dz)));
    EXPECT_NEAR(dd, (at(s, d + 1e-5, z) - at(s, d - 1e-5, z)) / 2e-5, 1e-5 * std::max(1.0, std::abs(dd)));
    for (size_t i = 0; i < s.size(); ++i) {
      const double h = 1e-7 * std::max(1.0, std::abs(s[i]));
      std::vector<double> a = s, b = s;
      a[i] += h, b[i] -= h;
      EXPECT_NEAR(ds[i], (at(a, d, z) - at(b, d, z)) / (2 * h), 1e-4 * std::max(1.0, std::abs(ds[i]))) << "param " << i;
    }
    // The prediction is the inverse of the correction.
    double back;
    ASSERT_TRUE(m.Corrected(g, s.data(), d, v, &back));
    EXPECT_NEAR(back, z, 1e-6);
  }
}

TEST(DepthModel, MeasurementEncodings) {
  DepthMeasurement mm;
  mm.unit_mm = 0.5;
  EXPECT_FALSE(mm.IsMeasurement(0));
  EXPECT_TRUE(mm.IsMeasurement(1));
  EXPECT_DOUBLE_EQ(mm.Value(2000), 1000.0);
  DepthMeasurement kinect;
  kinect.encoding = DepthEncoding::kKinectDisparity;
  kinect.invalid = 2047;
  EXPECT_TRUE(kinect.IsMeasurement(0));
  EXPECT_FALSE(kinect.IsMeasurement(2047));
  EXPECT_DOUBLE_EQ(kinect.Value(724), 724.0);
}

TEST(DepthModel, DepthPixelRaySeesTheShiftedIrPixel) {
  const double ir[9] = {570, 570, 320, 240, 0, 0, 0, 0, 0};
  const double shift[2] = {3.0, 0.0};
  double ray[3];
  ASSERT_TRUE((DepthPixelRay<PinholeModel>(ir, shift, 317.0, 240.0, ray)));
  EXPECT_NEAR(ray[0], 0.0, 1e-15);
  EXPECT_NEAR(ray[1], 0.0, 1e-15);
  // Depth pixel (0, 0) sees IR pixel (3, 0): x = (3 - 320) / 570, y = -240 / 570.
  ASSERT_TRUE((DepthPixelRay<PinholeModel>(ir, shift, 0.0, 0.0, ray)));
  EXPECT_NEAR(ray[0], -317.0 / 570.0, 1e-14);
  EXPECT_NEAR(ray[1], -240.0 / 570.0, 1e-14);
}

}  // namespace
}  // namespace rigcal
