#include "tandem/control/cartesian_servo.h"

#include <gtest/gtest.h>

namespace tandem::control {
namespace {

CartesianServoParams Linear(SaturationForm form, DampingMode damping) {
  CartesianServoParams p;
  p.form = form;
  p.damping = damping;
  return p;
}

TEST(CartesianServo, ForceOpposesPositionError) {
  const CartesianServoParams p;
  const Vec3 target(0.1, 0.2, 1.0);
  for (const Vec3& offset : {Vec3(0.02, 0, 0), Vec3(0, -0.5, 0.3), Vec3(-3, 2, 1)}) {
    const Vec3 f = CartesianServoForce(p, target, Vec3::Zero(), target + offset, Vec3::Zero(), 1);
    EXPECT_NEAR(f.normalized().dot(-offset.normalized()), 1.0, 1e-12);
  }
  // at the target and at rest: nothing, not NaN
  EXPECT_EQ(CartesianServoForce(p, target, Vec3::Zero(), target, Vec3::Zero(), 1), Vec3::Zero());
}

TEST(CartesianServo, DefaultHoldsA10KgSegmentWithinOneCentimetre) {
  // static balance under gravity: the sag where the spring carries m g
  const CartesianServoParams p;
  const double weight = 10 * 9.81;
  const Vec3 f =
      CartesianServoForce(p, Vec3::Zero(), Vec3::Zero(), Vec3(0, 0, -0.01), Vec3::Zero(), 1);
  EXPECT_GT(f.z(), weight * 0.99);
  EXPECT_LT(f.z(), weight * 1.05);
}

TEST(CartesianServo, BoundedAndPaperForms) {
  const Vec3 target = Vec3::Zero();
  const Vec3 far(0, 0, -2.0);  // a 2 m error, e.g. a body knocked away
  const auto bounded = Linear(SaturationForm::kBounded, DampingMode::kVelocityError);
  const auto paper = Linear(SaturationForm::kPaper, DampingMode::kVelocityError);
  EXPECT_NEAR(CartesianServoForce(bounded, target, Vec3::Zero(), far, Vec3::Zero(), 1).norm(),
              bounded.max_force, 1e-6);
  // Eq. 5 as written: k_p F(2) 2 ~ k_p = 1e4 N, ten times the bound
  EXPECT_NEAR(CartesianServoForce(paper, target, Vec3::Zero(), far, Vec3::Zero(), 1).norm(),
              paper.k_p * 0.5 * std::tanh(0.5 * paper.s * 2.0) * 2.0, 1e-6);
  // small errors: the paper form is much softer (quadratic)
  const Vec3 near(0, 0, -0.005);
  const double f_bounded =
      CartesianServoForce(bounded, target, Vec3::Zero(), near, Vec3::Zero(), 1).norm();
  const double f_paper =
      CartesianServoForce(paper, target, Vec3::Zero(), near, Vec3::Zero(), 1).norm();
  EXPECT_NEAR(f_bounded, bounded.k_p * 0.005, 0.5);
  EXPECT_LT(f_paper, f_bounded / 10);
}

TEST(CartesianServo, DampingModes) {
  const Vec3 p(0, 0, 1);
  const Vec3 v(1, 0, 0);  // [m/s] moving with the target
  const Vec3 v_hat(1, 0, 0);
  const auto absolute = Linear(SaturationForm::kBounded, DampingMode::kAbsoluteVelocity);
  const auto error = Linear(SaturationForm::kBounded, DampingMode::kVelocityError);
  // on target and moving with it: velocity-error damping applies nothing
  EXPECT_EQ(CartesianServoForce(error, p, v_hat, p, v, 1), Vec3::Zero());
  // Eq. 5 drags against the motion
  EXPECT_TRUE(CartesianServoForce(absolute, p, v_hat, p, v, 1).isApprox(-absolute.d_p * v));
  // its steady lag behind a target moving at 1 m/s: d_p / k_p = 6.3 cm
  const double lag = absolute.d_p * 1.0 / absolute.k_p;
  EXPECT_NEAR(lag, 0.063, 1e-3);
  auto linear = absolute;
  linear.max_force = 1e12;  // spring and damper balance exactly for a linear spring
  EXPECT_NEAR(CartesianServoForce(linear, p, v_hat, p - Vec3(lag, 0, 0), v, 1).norm(), 0.0, 1e-6);
  // a zero target velocity makes both modes agree
  EXPECT_EQ(CartesianServoForce(error, p, Vec3::Zero(), p, v, 1),
            CartesianServoForce(absolute, p, Vec3::Zero(), p, v, 1));
}

TEST(CartesianServo, WeightScalesAndClamps) {
  const CartesianServoParams p;
  const Vec3 target(0, 0, 1), pos(0.03, -0.02, 0.95), vel(0.2, 0.1, -0.4), v_hat(0.1, 0, 0);
  const Vec3 full = CartesianServoForce(p, target, v_hat, pos, vel, 1.0);
  EXPECT_TRUE(CartesianServoForce(p, target, v_hat, pos, vel, 0.125).isApprox(0.125 * full));
  EXPECT_EQ(CartesianServoForce(p, target, v_hat, pos, vel, 0.0), Vec3::Zero());
  EXPECT_EQ(CartesianServoForce(p, target, v_hat, pos, vel, -0.5), Vec3::Zero());
  EXPECT_EQ(CartesianServoForce(p, target, v_hat, pos, vel, 3.0), full);
  const Vec3 t = OrientationServoTorque(p, AxisRotation(2, 0.3), Vec3::Zero(), Quat::Identity(),
                                        Vec3::Zero(), 1.0);
  EXPECT_TRUE(OrientationServoTorque(p, AxisRotation(2, 0.3), Vec3::Zero(), Quat::Identity(),
                                     Vec3::Zero(), 0.5)
                  .isApprox(0.5 * t));
}

TEST(OrientationServo, TurnsTowardsTargetInWorldFrame) {
  CartesianServoParams p;
  p.max_torque = 1e9;  // close to linear, to check the gain
  // body rotated 90 deg about world Z, target 90 deg about X on top of that: the world error
  // target * current^-1 is 90 deg about world X, whatever the body frame says
  const Quat current = AxisRotation(2, kPi / 2);
  const Quat target = AxisRotation(0, kPi / 2) * current;
  const Vec3 t = OrientationServoTorque(p, target, Vec3::Zero(), current, Vec3::Zero(), 1);
  EXPECT_TRUE(t.isApprox(Vec3(p.k_r * kPi / 2, 0, 0), 1e-6)) << t.transpose();
  // q and -q are the same target
  const Quat neg(-target.w(), -target.x(), -target.y(), -target.z());
  EXPECT_TRUE(OrientationServoTorque(p, neg, Vec3::Zero(), current, Vec3::Zero(), 1).isApprox(t));
  // switched off
  p.track_orientation = false;
  EXPECT_EQ(OrientationServoTorque(p, target, Vec3::Zero(), current, Vec3::Zero(), 1),
            Vec3::Zero());
}

TEST(OrientationServo, DampsAngularVelocityError) {
  const CartesianServoParams p;
  const Vec3 w(0, 0, 2), w_hat(0, 0, 0.5);
  EXPECT_TRUE(OrientationServoTorque(p, Quat::Identity(), w_hat, Quat::Identity(), w, 1)
                  .isApprox(-p.d_r * (w - w_hat)));
}

TEST(CartesianServo, WrenchCombinesBoth) {
  const CartesianServoParams p;
  BodyState target{.position_w = Vec3(0, 0, 1), .rotation_w = AxisRotation(1, 0.2)};
  BodyState current{.position_w = Vec3(0, 0.05, 1), .velocity_w = Vec3(0, 0.1, 0)};
  const Wrench w = CartesianServo(p, target, current, 0.5);
  EXPECT_EQ(w.force_w, CartesianServoForce(p, target.position_w, target.velocity_w,
                                           current.position_w, current.velocity_w, 0.5));
  EXPECT_GT(w.torque_w.y(), 0.0);
  EXPECT_NEAR(w.torque_w.x(), 0.0, 1e-12);
}

TEST(CartesianServoParamsForBody, ReproducesDefaultsAndScalesWithMass) {
  const CartesianServoParams d;
  const CartesianServoParams p = CartesianServoParamsForBody(10.0, 0.15);
  EXPECT_NEAR(p.k_p / d.k_p, 1.0, 0.02);
  EXPECT_NEAR(p.d_p / d.d_p, 1.0, 0.02);
  EXPECT_NEAR(p.max_force / d.max_force, 1.0, 0.02);
  EXPECT_NEAR(p.s / d.s, 1.0, 0.02);
  EXPECT_NEAR(p.k_r / d.k_r, 1.0, 0.02);
  EXPECT_NEAR(p.d_r / d.d_r, 1.0, 0.02);
  EXPECT_NEAR(p.max_torque / d.max_torque, 1.0, 0.02);
  // critical damping at 5 Hz for any mass: d^2 = 4 k m
  const CartesianServoParams hand = CartesianServoParamsForBody(0.43, 0.0015);
  EXPECT_NEAR(hand.d_p * hand.d_p, 4 * hand.k_p * 0.43, 1e-9);
  EXPECT_NEAR(std::sqrt(hand.k_p / 0.43) / (2 * kPi), 5.0, 1e-12);
  EXPECT_NEAR(hand.max_force, 43.0, 1e-12);
}

// A 10 kg point mass under gravity, servoed at y = 1 with the defaults at 1 kHz (semi-implicit
// Euler, as MuJoCo's integrator): follows a 1 m/s target within 2 cm, the acceptance budget.
TEST(CartesianServo, TracksMovingTargetAtOneKilohertz) {
  const CartesianServoParams p;
  const double m = 10, dt = 1e-3;
  const Vec3 g(0, 0, -9.81);
  Vec3 x(0, 0, 1), v = Vec3::Zero();
  double worst_after_settling = 0;
  for (int i = 0; i < 3000; ++i) {
    const double t = i * dt;
    // a walk-like target: 1 m/s forward plus a 5 cm, 2 Hz bob
    const Vec3 target(t, 0, 1 + 0.05 * std::sin(4 * kPi * t));
    const Vec3 target_v(1, 0, 0.05 * 4 * kPi * std::cos(4 * kPi * t));
    const Vec3 f = CartesianServoForce(p, target, target_v, x, v, 1.0);
    v += dt * (f / m + g);
    x += dt * v;
    if (t > 0.5) worst_after_settling = std::max(worst_after_settling, (x - target).norm());
  }
  EXPECT_LT(worst_after_settling, 0.02);
}

}  // namespace
}  // namespace tandem::control
