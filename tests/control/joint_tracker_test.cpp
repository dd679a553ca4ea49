#include "tandem/control/joint_tracker.h"

#include <gtest/gtest.h>

#include <limits>

namespace tandem::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Quat Negated(const Quat& q) { return Quat(-q.w(), -q.x(), -q.y(), -q.z()); }

TEST(BallJointError, KnownRotations) {
  EXPECT_TRUE(BallJointError(Quat::Identity(), AxisRotation(0, kPi / 2))
                  .isApprox(Vec3(kPi / 2, 0, 0), 1e-12));
  EXPECT_TRUE(BallJointError(AxisRotation(1, 0.3), AxisRotation(1, -0.2))
                  .isApprox(Vec3(0, -0.5, 0), 1e-12));
  EXPECT_EQ(BallJointError(AxisRotation(2, 0.7), AxisRotation(2, 0.7)), Vec3::Zero());
  // the long way round is not taken: 270 deg about X is -90 deg about X
  EXPECT_TRUE(BallJointError(Quat::Identity(), AxisRotation(0, 1.5 * kPi))
                  .isApprox(Vec3(-kPi / 2, 0, 0), 1e-12));
}

TEST(BallJointError, IsInTheChildFrame) {
  // parent->child rotation 90 deg about Z; the target adds 0.4 rad about the child's own X,
  // which is the parent's Y: the error must read (0.4, 0, 0), not (0, 0.4, 0)
  const Quat current = AxisRotation(2, kPi / 2);
  const Quat target = current * AxisRotation(0, 0.4);
  EXPECT_TRUE(BallJointError(current, target).isApprox(Vec3(0.4, 0, 0), 1e-12));
}

TEST(BallJointTorque, SignFlippedQuaternionsGiveTheSameTorque) {
  const JointTrackerParams p;
  const Quat q = AxisRotation(0, 0.3) * AxisRotation(1, -0.8);
  const Quat q_hat = AxisRotation(2, 1.1) * AxisRotation(0, 0.2);
  const Vec3 w(0.3, -0.1, 0.5);
  const Vec3 tau = BallJointTorque(p, q, w, q_hat, Vec3::Zero(), 100);
  EXPECT_GT(tau.norm(), 1.0);
  for (const auto& [a, b] : {std::pair{Negated(q), q_hat}, std::pair{q, Negated(q_hat)},
                             std::pair{Negated(q), Negated(q_hat)}}) {
    EXPECT_TRUE(BallJointTorque(p, a, w, b, Vec3::Zero(), 100).isApprox(tau, 1e-12));
  }
}

TEST(BallJointTorque, Eq7WithLinearSpring) {
  JointTrackerParams p;
  p.max_torque = kInf;
  p.damping = DampingMode::kAbsoluteVelocity;
  const Vec3 w(0.5, 0, 0);
  const Vec3 tau = BallJointTorque(p, Quat::Identity(), w, AxisRotation(1, 0.1),
                                   Vec3(9, 9, 9) /* ignored */, kInf);
  EXPECT_TRUE(tau.isApprox(Vec3(-p.d_q * 0.5, p.k_q * 0.1, 0), 1e-12)) << tau.transpose();
}

TEST(BallJointTorque, ClampedToStrengthInMagnitude) {
  const JointTrackerParams p;
  const Vec3 w(-40, 30, 0);  // [rad/s] a violent swing, damping far past the strength
  const Vec3 tau = BallJointTorque(p, Quat::Identity(), w, AxisRotation(2, 1.0), Vec3::Zero(), 50);
  EXPECT_NEAR(tau.norm(), 50.0, 1e-9);
  // direction kept: along spring (saturated at the strength) plus damping
  const Vec3 unclamped = SaturatedSpring(Vec3(0, 0, 1.0), p.k_q, 50, p.s, p.form) - p.d_q * w;
  EXPECT_GT(unclamped.norm(), 500.0);
  EXPECT_NEAR(tau.normalized().dot(unclamped.normalized()), 1.0, 1e-12);
  // the spring alone saturates below the strength in the bounded form
  const Vec3 spring =
      BallJointTorque(p, Quat::Identity(), Vec3::Zero(), AxisRotation(2, 1.0), Vec3::Zero(), 50);
  EXPECT_LT(spring.norm(), 50.0);
  EXPECT_GT(spring.norm(), 49.0);
  EXPECT_EQ(BallJointTorque(p, Quat::Identity(), w, AxisRotation(2, 1.0), Vec3::Zero(), 0),
            Vec3::Zero());
}

TEST(HingeJoint, ErrorWrapsToMinusPiPi) {
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), kPi);
  EXPECT_NEAR(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(-7.0), -7.0 + 2 * kPi, 1e-12);
  // 170 deg to -170 deg is +20 deg, not -340 deg
  const double deg = kPi / 180;
  EXPECT_NEAR(HingeJointError(170 * deg, -170 * deg), 20 * deg, 1e-12);
  EXPECT_NEAR(HingeJointError(-170 * deg, 170 * deg), -20 * deg, 1e-12);
}

TEST(HingeJoint, TorqueTowardsTargetAndClamped) {
  JointTrackerParams p;
  p.damping = DampingMode::kVelocityError;
  const double deg = kPi / 180;
  // wrapped: pushes the short way (positive) across the +-pi seam
  EXPECT_GT(HingeJointTorque(p, 170 * deg, 0, -170 * deg, 0, 200), 0.0);
  // small error: stiffness k_q
  EXPECT_NEAR(HingeJointTorque(p, 0.0, 0.0, 1e-4, 0.0, 200), p.k_q * 1e-4, 1e-6);
  // velocity error damping
  EXPECT_NEAR(HingeJointTorque(p, 0.2, 1.5, 0.2, 0.5, 200), -p.d_q * 1.0, 1e-12);
  // strength
  EXPECT_DOUBLE_EQ(HingeJointTorque(p, 0.0, -100.0, 0.5, 0.0, 80), 80.0);
  EXPECT_DOUBLE_EQ(HingeJointTorque(p, 0.0, 100.0, -0.5, 0.0, 80), -80.0);
}

TEST(HingeJoint, AngleOfALocalRotation) {
  const Vec3 axis = Vec3(1, 1, 0).normalized();
  EXPECT_NEAR(HingeAngle(RotationVectorToQuat(0.8 * axis), axis), 0.8, 1e-12);
  EXPECT_NEAR(HingeAngle(RotationVectorToQuat(-2.5 * axis), axis), -2.5, 1e-12);
  EXPECT_NEAR(HingeAngle(Negated(RotationVectorToQuat(0.8 * axis)), axis), 0.8, 1e-12);
  // a swing about a perpendicular axis adds no twist
  const Quat swing = RotationVectorToQuat(0.5 * Vec3(0, 0, 1));
  EXPECT_NEAR(HingeAngle(swing * RotationVectorToQuat(0.3 * axis), axis), 0.3, 1e-12);
}

TEST(JointTrackerParams, ScaledForStrength) {
  const JointTrackerParams p;
  const JointTrackerParams wrist = ScaledForStrength(p, 20.0);
  EXPECT_DOUBLE_EQ(wrist.k_q, p.k_q * 0.2);
  EXPECT_DOUBLE_EQ(wrist.d_q, p.d_q * 0.2);
  EXPECT_EQ(wrist.max_torque, kInf);
  // explicit-Euler damping limit on a ~0.004 kg m^2 hand at 1 kHz: d dt / I < 2
  EXPECT_GT(p.d_q * 1e-3 / 0.004, 2.0);
  EXPECT_LT(wrist.d_q * 1e-3 / 0.004, 2.0);
  JointTrackerParams bounded = p;
  bounded.max_torque = 50;
  EXPECT_DOUBLE_EQ(ScaledForStrength(bounded, 0.0).max_torque, 0.0);
}

}  // namespace
}  // namespace tandem::control
