#include "residuals/depth_model.h"

#include <gtest/gtest.h>

namespace rigcal {
namespace {

TEST(DepthModel, UncorrectInvertsCorrectOverTheRange) {
  // W of the paper's size: a few mm at 1 m, about 15 mm at 3 m for |D| ~ 1.
  const double W[3] = {0.5, 0.0005, 1.3e-6};
  for (double z = 400; z <= 4000; z += 100) {
    for (double d : {-1.5, -0.3, 0.0, 0.8, 2.0}) {
      double zm;
      ASSERT_TRUE(UncorrectDepth(W, z, d, &zm));
      EXPECT_NEAR(CorrectDepth(W, zm, d), z, 1e-9);
    }
  }
  EXPECT_NEAR(DepthMagnitude(W, 1000.0), 0.5 + 0.5 + 1.3, 1e-12);
}

TEST(DepthModel, DepthPixelRaySeesTheShiftedIrPixel) {
  const double ir[9] = {570, 570, 320, 240, 0, 0, 0, 0, 0};
  const double shift[2] = {3.0, 0.0};
  double ray[3];
  ASSERT_TRUE((DepthPixelRay<PinholeModel>(ir, shift, 317.0, 240.0, ray)));
  EXPECT_NEAR(ray[0], 0.0, 1e-15);
  EXPECT_NEAR(ray[1], 0.0, 1e-15);
}

}  // namespace
}  // namespace rigcal
