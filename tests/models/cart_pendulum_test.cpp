#include "tandem/models/cart_pendulum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tandem/models/balance.h"

namespace tandem::models {
namespace {

constexpr CartPendulumParams kParams{.cart_mass = 10, .pendulum_mass = 60, .length = 1.0};

Eigen::Vector4d AsVector(const CartPendulumState& s) {
  return {s.position, s.velocity, s.angle, s.angular_velocity};
}
CartPendulumState AsState(const Eigen::Vector4d& v) { return {v[0], v[1], v[2], v[3]}; }

TEST(CartPendulum, LinearizationMatchesNumericalJacobian) {
  const LinearCartPendulum lin = LinearizeCartPendulum(kParams);
  const double h = 1e-6;
  const Eigen::Vector4d s0 = Eigen::Vector4d::Zero();
  for (int j = 0; j < 4; ++j) {
    Eigen::Vector4d plus = s0, minus = s0;
    plus[j] += h;
    minus[j] -= h;
    const Eigen::Vector4d col = (AsVector(CartPendulumDerivative(kParams, AsState(plus), 0)) -
                                 AsVector(CartPendulumDerivative(kParams, AsState(minus), 0))) /
                                (2 * h);
    EXPECT_LT((col - lin.a.col(j)).cwiseAbs().maxCoeff(), 1e-6) << "column " << j;
  }
  const Eigen::Vector4d b_num = (AsVector(CartPendulumDerivative(kParams, AsState(s0), h)) -
                                 AsVector(CartPendulumDerivative(kParams, AsState(s0), -h))) /
                                (2 * h);
  EXPECT_LT((b_num - lin.b).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(CartPendulum, LinearModelIsTheLinearization) {
  const LinearCartPendulum lin = LinearizeCartPendulum(kParams);
  const CartPendulumState s{
      .position = 0.3, .velocity = -0.7, .angle = 0.4, .angular_velocity = 1.1};
  const Eigen::Vector4d expected = lin.a * AsVector(s) + lin.b * 25.0;
  EXPECT_LT(
      (AsVector(LinearCartPendulumDerivative(kParams, s, 25.0)) - expected).cwiseAbs().maxCoeff(),
      1e-12);
  // one RK4 step of a linear system with u held matches exp(A h) s + ∫ exp(A t) dt B u to O(h^5)
  const double h = 1e-3;
  CartPendulumState stepped = s;
  StepLinearCartPendulum(kParams, 25.0, h, stepped);
  Eigen::Matrix<double, 5, 5> aug = Eigen::Matrix<double, 5, 5>::Zero();
  aug.topLeftCorner<4, 4>() = lin.a * h;
  aug.topRightCorner<4, 1>() = lin.b * 25.0 * h;
  Eigen::Matrix<double, 5, 5> e = Eigen::Matrix<double, 5, 5>::Identity(), term = e;
  for (int k = 1; k < 20; ++k) {
    term = term * aug / k;
    e += term;
  }
  Eigen::Matrix<double, 5, 1> s5;
  s5 << AsVector(s), 1.0;
  EXPECT_LT((AsVector(stepped) - (e * s5).head<4>()).cwiseAbs().maxCoeff(), 1e-11);
}

// The balance loop designed on the linearization recovers the linear model from any lean; the
// exact pendulum from the same lean falls (the reason the CIPC simulates the linear model).
TEST(Balance, LinearModelRecoversFromLeansTheExactOneCannot) {
  auto c = DesignBalanceController(kParams);
  ASSERT_TRUE(c.ok());
  CartPendulumState linear{.angle = 1.2}, exact{.angle = 1.2};
  bool exact_fell = false;
  for (int i = 0; i < 5000; ++i) {
    StepLinearCartPendulum(kParams, BalanceForce(*c, linear, 0.0), 1e-3, linear);
    StepCartPendulum(kParams, BalanceForce(*c, exact, 0.0), 1e-3, exact);
    exact_fell = exact_fell || !(std::abs(exact.angle) < 0.5 * std::numbers::pi);
  }
  EXPECT_LT(std::abs(linear.angle), 1e-6);
  EXPECT_LT(std::abs(linear.velocity), 1e-6);
  EXPECT_TRUE(exact_fell);
}

TEST(CartPendulum, UncontrolledPendulumFallsAndConservesEnergy) {
  // with u = 0 horizontal momentum (M ẋ + m (ẋ + l φ̇ cos φ)) is conserved
  CartPendulumState s{.angle = 0.05};
  const double p0 =
      kParams.cart_mass * s.velocity + kParams.pendulum_mass * s.MassVelocity(kParams);
  for (int i = 0; i < 100; ++i) StepCartPendulum(kParams, 0.0, 1e-3, s);
  const double p1 =
      kParams.cart_mass * s.velocity + kParams.pendulum_mass * s.MassVelocity(kParams);
  EXPECT_GT(s.angle, 0.05);  // it falls
  EXPECT_NEAR(p1, p0, 1e-9);
}

TEST(Balance, RecoversFromTiltOnTheNonlinearModel) {
  auto c = DesignBalanceController(kParams);
  ASSERT_TRUE(c.ok()) << c.error().message();
  CartPendulumState s{.angle = 0.3};
  for (int i = 0; i < 5000; ++i) StepCartPendulum(kParams, BalanceForce(*c, s, 0.0), 1e-3, s);
  EXPECT_NEAR(s.angle, 0.0, 1e-4);
  EXPECT_NEAR(s.velocity, 0.0, 1e-4);
}

TEST(Balance, TracksVelocityReference) {
  auto c = DesignBalanceController(kParams);
  ASSERT_TRUE(c.ok());
  CartPendulumState s;
  const double dt = 1.0 / 120;
  double max_lean = 0;
  for (int i = 0; i < 360; ++i) {  // 3 s
    const double reference = i < 120 ? 1.0 : -0.5;
    StepCartPendulum(kParams, BalanceForce(*c, s, reference), dt, s);
    max_lean = std::max(max_lean, std::abs(s.angle));
  }
  EXPECT_NEAR(s.velocity, -0.5, 1e-3);
  EXPECT_NEAR(s.MassVelocity(kParams), -0.5, 1e-3);
  EXPECT_NEAR(s.angle, 0.0, 1e-3);
  EXPECT_GT(max_lean, 0.01);  // it leans to accelerate
  EXPECT_LT(max_lean, 0.7);   // a 1.5 m/s step in the reference
}

TEST(Balance, RefusesNonPositiveParameters) {
  auto c = DesignBalanceController({.cart_mass = 0});
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.error().where, "cart_mass");
  auto w = DesignBalanceController(kParams, {.force = 0});
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().where, "force weight");
}

}  // namespace
}  // namespace tandem::models
