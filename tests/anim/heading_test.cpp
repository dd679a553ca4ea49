#include "tandem/anim/heading.h"

#include <gtest/gtest.h>

namespace tandem::anim {
namespace {

TEST(HeadingTest, YawOnlyRotationGivesItsAngle) {
  for (double yaw : {-3.0, -1.0, 0.0, 0.5, 2.9}) {
    EXPECT_NEAR(HeadingAngle(AxisRotation(2, yaw)), yaw, 1e-12);
  }
}

TEST(HeadingTest, IgnoresPitchAndRollAfterYaw) {
  // yaw first, then a lean forward and a roll in the turned frame
  const Quat q = AxisRotation(2, 1.2) * AxisRotation(1, 0.3) * AxisRotation(0, -0.2);
  const Transform h = HeadingFrame(Transform{q, Vec3(1, 2, 0.9)});
  // the heading frame's forward axis is the body's forward axis projected on the ground
  const Vec3 fwd = q * Vec3::UnitX();
  const Vec3 flat = Vec3(fwd.x(), fwd.y(), 0).normalized();
  EXPECT_LT(((h.rotation * Vec3::UnitX()) - flat).norm(), 0.05);
  EXPECT_LT((h.rotation * Vec3::UnitZ() - Vec3::UnitZ()).norm(), 1e-12);
  EXPECT_LT((h.translation - Vec3(1, 2, 0)).norm(), 1e-12);
}

TEST(HeadingTest, DegenerateHalfTurnIsZero) { EXPECT_EQ(HeadingAngle(AxisRotation(0, kPi)), 0.0); }

}  // namespace
}  // namespace tandem::anim
