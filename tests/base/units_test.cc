#include "calib/base/units.h"

#include <gtest/gtest.h>

#include <cmath>

namespace calib {
namespace {

TEST(Units, DegreesAndRadiansAgreeWithClosedForms) {
  EXPECT_DOUBLE_EQ(DegToRad(180.0), std::acos(-1.0));
  EXPECT_DOUBLE_EQ(DegToRad(90.0), std::atan2(1.0, 0.0));
  EXPECT_DOUBLE_EQ(RadToDeg(std::atan(1.0)), 45.0);
  EXPECT_DOUBLE_EQ(kDegToRad * kRadToDeg, 1.0);
  for (double d = -720.0; d <= 720.0; d += 17.5) EXPECT_NEAR(RadToDeg(DegToRad(d)), d, 1e-12);
}

}  // namespace
}  // namespace calib
