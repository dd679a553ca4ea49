#include "tandem/models/cart_pendulum.h"

#include <gtest/gtest.h>

#include <cmath>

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
