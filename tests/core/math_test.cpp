#include "tandem/core/math.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace tandem {
namespace {

TEST(MathTest, RotationVectorRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 axis = Vec3(u(rng), u(rng), u(rng)).normalized();
    const double angle = std::abs(u(rng)) * kPi * 0.999;
    const Vec3 v = axis * angle;
    const Vec3 back = QuatToRotationVector(RotationVectorToQuat(v));
    EXPECT_LT((back - v).norm(), 1e-12) << "i=" << i;
  }
}

// The series branch (angles below about 0.2 rad) and atan2 agree, and round trips stay exact
// on both sides of the switch.
TEST(MathTest, RotationVectorSeriesMatchesAtan2) {
  for (double angle = 1e-9; angle < 0.5; angle *= 1.05) {
    const Vec3 v = Vec3(0.36, -0.48, 0.8) * angle;
    const Vec3 back = QuatToRotationVector(RotationVectorToQuat(v));
    EXPECT_LT((back - v).norm(), 1e-12 * std::max(1.0, angle)) << angle;
  }
}

// Callers pass products of unit quaternions without normalizing them (the servo and the joint
// tracker, every step): a scaled quaternion must give the same rotation vector, on the series
// branch, the atan2 branch and the first-order one.
TEST(MathTest, RotationVectorIgnoresQuaternionScale) {
  for (double angle : {1e-13, 1e-6, 0.05, 0.19, 0.21, 1.0, 3.0}) {
    const Vec3 v = Vec3(0.36, -0.48, 0.8) * angle;
    const Quat q = RotationVectorToQuat(v);
    for (double scale : {1.0 - 1e-9, 1.0 + 1e-9, 0.5, 3.0}) {
      const Quat scaled(scale * q.w(), scale * q.x(), scale * q.y(), scale * q.z());
      EXPECT_LT((QuatToRotationVector(scaled) - v).norm(), 1e-12 * std::max(1.0, angle))
          << angle << " " << scale;
    }
  }
}

TEST(MathTest, RotationVectorTakesShortArcForNegatedQuaternion) {
  const Quat q = RotationVectorToQuat(Vec3(0.3, 0, 0));
  const Quat neg(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_LT((QuatToRotationVector(neg) - Vec3(0.3, 0, 0)).norm(), 1e-12);
}

TEST(MathTest, RotationVectorSmallAngles) {
  const Vec3 v(1e-14, -2e-14, 3e-14);
  EXPECT_LT((QuatToRotationVector(RotationVectorToQuat(v)) - v).norm(), 1e-20);
  EXPECT_EQ(QuatToRotationVector(Quat::Identity()), Vec3::Zero());
}

TEST(MathTest, AngularDistance) {
  const Quat a = AxisRotation(2, 0.25);
  const Quat b = AxisRotation(2, -0.5);
  EXPECT_NEAR(QuatAngularDistance(a, b), 0.75, 1e-12);
  EXPECT_NEAR(QuatAngularDistance(a, a), 0.0, 1e-12);
}

TEST(MathTest, AxisRotationMatchesAngleAxis) {
  for (int axis = 0; axis < 3; ++axis) {
    const Quat q = AxisRotation(axis, 0.7);
    const Quat ref(Eigen::AngleAxisd(0.7, Vec3::Unit(axis)));
    EXPECT_LT(QuatAngularDistance(q, ref), 1e-12);
  }
}

TEST(MathTest, TransformComposeAndInverse) {
  const Transform a{AxisRotation(2, kPi / 2), Vec3(1, 0, 0)};
  const Transform b{AxisRotation(0, 0.3), Vec3(0, 2, 0)};
  const Vec3 p(0.1, 0.2, 0.3);
  EXPECT_LT(((a * b).Apply(p) - a.Apply(b.Apply(p))).norm(), 1e-12);
  EXPECT_LT(((a * a.Inverse()).Apply(p) - p).norm(), 1e-12);
  EXPECT_LT((a.Matrix() * p.homogeneous()).head<3>().isApprox(a.Apply(p)) ? 0.0 : 1.0, 0.5);
}

}  // namespace
}  // namespace tandem
