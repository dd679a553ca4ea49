#include "tandem/models/lqr.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "tandem/models/balance.h"
#include "tandem/models/cart_pendulum.h"

namespace tandem::models {
namespace {

// An independent solution: integrate the Riccati differential equation
// dP/dτ = AᵀP + PA − P B R⁻¹ Bᵀ P + Q from P = 0 (RK4) to its steady state, which is the
// stabilizing CARE solution when (A, B) is stabilizable and (A, Q) detectable.
Eigen::MatrixXd RiccatiFlowSolution(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                    const Eigen::MatrixXd& q, const Eigen::MatrixXd& r, double dt) {
  const Eigen::MatrixXd s = b * r.inverse() * b.transpose();
  const auto flow = [&](const Eigen::MatrixXd& p) -> Eigen::MatrixXd {
    return a.transpose() * p + p * a - p * s * p + q;
  };
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(a.rows(), a.cols());
  for (int i = 0; i < 2'000'000; ++i) {
    const Eigen::MatrixXd k1 = flow(p);
    const Eigen::MatrixXd k2 = flow(p + 0.5 * dt * k1);
    const Eigen::MatrixXd k3 = flow(p + 0.5 * dt * k2);
    const Eigen::MatrixXd k4 = flow(p + dt * k3);
    const Eigen::MatrixXd step = dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    p += step;
    if (step.cwiseAbs().maxCoeff() < 1e-14 * std::max(1.0, p.cwiseAbs().maxCoeff())) break;
  }
  return p;
}

Eigen::MatrixXd Residual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                         const Eigen::MatrixXd& q, const Eigen::MatrixXd& r,
                         const Eigen::MatrixXd& p) {
  return a.transpose() * p + p * a - p * b * r.inverse() * b.transpose() * p + q;
}

TEST(Care, ScalarMatchesClosedForm) {
  // 2 a p − p² b² / r + q = 0  →  p = r (a + sqrt(a² + b² q / r)) / b²
  const double a = 1.5, b = 2.0, q = 3.0, r = 0.5;
  auto sol = SolveCare(Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b),
                       Eigen::MatrixXd::Constant(1, 1, q), Eigen::MatrixXd::Constant(1, 1, r));
  ASSERT_TRUE(sol.ok()) << sol.error().message();
  const double p = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
  EXPECT_NEAR(sol->p(0, 0), p, 1e-12 * p);
  EXPECT_NEAR(sol->k(0, 0), b * p / r, 1e-12 * b * p / r);
  EXPECT_LT(sol->residual, 1e-12);
}

TEST(Care, DoubleIntegratorMatchesClosedForm) {
  // A = [0 1; 0 0], B = [0; 1], Q = diag(q1, q2), R = r:
  // K = [sqrt(q1/r), sqrt(q2/r + 2 sqrt(q1/r))]
  const double q1 = 4.0, q2 = 0.7, r = 0.25;
  Eigen::MatrixXd a(2, 2), b(2, 1), q(2, 2), rr(1, 1);
  a << 0, 1, 0, 0;
  b << 0, 1;
  q << q1, 0, 0, q2;
  rr << r;
  auto sol = SolveCare(a, b, q, rr);
  ASSERT_TRUE(sol.ok()) << sol.error().message();
  EXPECT_NEAR(sol->k(0, 0), std::sqrt(q1 / r), 1e-10);
  EXPECT_NEAR(sol->k(0, 1), std::sqrt(q2 / r + 2 * std::sqrt(q1 / r)), 1e-10);
  EXPECT_LT(Residual(a, b, q, rr, sol->p).cwiseAbs().maxCoeff(), 1e-9);
}

struct PendulumCase {
  CartPendulumParams params;
  BalanceWeights weights;
};

class PendulumCare : public ::testing::TestWithParam<PendulumCase> {};

TEST_P(PendulumCare, BalanceGainMatchesRiccatiFlow) {
  const auto& [params, w] = GetParam();
  auto c = DesignBalanceController(params, w);
  ASSERT_TRUE(c.ok()) << c.error().message();
  Eigen::Matrix3d a_z;
  Eigen::Vector3d b_z;
  VelocitySubsystem(params, a_z, b_z);
  const Eigen::MatrixXd q = BalanceStateWeight(params, w);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Constant(1, 1, w.force);
  auto sol = SolveCare(a_z, b_z, q, r);
  ASSERT_TRUE(sol.ok());
  RecordProperty("care_residual", std::to_string(sol->residual));
  EXPECT_LT(sol->residual, 1e-9);
  EXPECT_LT(c->care_residual, 1e-9);
  const Eigen::MatrixXd p_flow = RiccatiFlowSolution(a_z, b_z, q, r, 1e-3);
  const Eigen::RowVectorXd k_flow = (r.inverse() * b_z.transpose() * p_flow).row(0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c->k(i), k_flow(i), 1e-6 * std::max(1.0, std::abs(k_flow(i)))) << "K(" << i << ")";
  }
  EXPECT_LT(c->closed_loop_abscissa, -0.1);
  EXPECT_LT(SpectralAbscissa(a_z - b_z * c->k), 0.0);
}

TEST_P(PendulumCare, FullStateGainMatchesRiccatiFlow) {
  const auto& [params, w] = GetParam();
  const LinearCartPendulum lin = LinearizeCartPendulum(params);
  const Eigen::MatrixXd q =
      Eigen::Vector4d(1.0, w.velocity, w.angle, w.angular_velocity).asDiagonal();
  const Eigen::MatrixXd r = Eigen::MatrixXd::Constant(1, 1, w.force);
  auto sol = SolveCare(lin.a, lin.b, q, r);
  ASSERT_TRUE(sol.ok()) << sol.error().message();
  EXPECT_LT(sol->residual, 1e-9);
  const Eigen::MatrixXd p_flow = RiccatiFlowSolution(lin.a, lin.b, q, r, 1e-3);
  EXPECT_LT((sol->p - p_flow).cwiseAbs().maxCoeff(), 1e-6 * p_flow.cwiseAbs().maxCoeff());
  EXPECT_LT(SpectralAbscissa(lin.a - lin.b * sol->k), 0.0);
}

INSTANTIATE_TEST_SUITE_P(
    TwoParameterSets, PendulumCare,
    ::testing::Values(PendulumCase{{.cart_mass = 10, .pendulum_mass = 60, .length = 1.0}, {}},
                      PendulumCase{{.cart_mass = 2, .pendulum_mass = 75, .length = 0.85},
                                   {.velocity = 5,
                                    .mass_velocity = 0,
                                    .angle = 1,
                                    .angular_velocity = 0.1,
                                    .force = 1e-3}},
                      PendulumCase{{.cart_mass = 5, .pendulum_mass = 55, .length = 0.95},
                                   {.mass_velocity = 50, .force = 1e-6}}));

// [cost] ∫ zᵀQz + uᵀRu dt along the linear closed loop ż = (A − BK) z from z0 (RK4, 30 s).
double ClosedLoopCost(const Eigen::Matrix3d& a, const Eigen::Vector3d& b, const Eigen::Matrix3d& q,
                      double r, const Eigen::RowVector3d& k, Eigen::Vector3d z) {
  const Eigen::Matrix3d f = a - b * k;
  const Eigen::Matrix3d w = q + k.transpose() * r * k;  // running cost zᵀ W z
  const double dt = 1e-3;
  double cost = 0;
  // integrate the augmented system (z, J) so the cost gets the same fourth-order accuracy
  const auto rate = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return f * x; };
  for (int i = 0; i < 15'000; ++i) {
    const Eigen::Vector3d k1 = rate(z), k2 = rate(z + 0.5 * dt * k1), k3 = rate(z + 0.5 * dt * k2);
    const Eigen::Vector3d k4 = rate(z + dt * k3);
    const auto running = [&](const Eigen::Vector3d& x) { return x.dot(w * x); };
    cost += dt / 6.0 *
            (running(z) + 2 * running(z + 0.5 * dt * k1) + 2 * running(z + 0.5 * dt * k2) +
             running(z + dt * k3));
    z += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return cost;
}

TEST(Care, PendulumGainIsOptimal) {
  // the LQR cost from z0 is z0ᵀ P z0, and any other gain costs more
  const CartPendulumParams params{.cart_mass = 10, .pendulum_mass = 60, .length = 1.0};
  const BalanceWeights w;
  Eigen::Matrix3d a_z;
  Eigen::Vector3d b_z;
  VelocitySubsystem(params, a_z, b_z);
  const Eigen::MatrixXd q = BalanceStateWeight(params, w);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Constant(1, 1, w.force);
  auto sol = SolveCare(a_z, b_z, q, r);
  ASSERT_TRUE(sol.ok());
  const Eigen::Vector3d z0(0.5, 0.05, -0.1);
  const Eigen::Matrix3d q3 = q;
  const Eigen::RowVector3d k_opt = sol->k.row(0);
  const double optimal = ClosedLoopCost(a_z, b_z, q3, w.force, k_opt, z0);
  EXPECT_NEAR(optimal, z0.dot(sol->p * z0), 1e-6 * optimal);
  for (int i = 0; i < 3; ++i) {
    for (double factor : {0.95, 1.05}) {
      Eigen::RowVector3d k = k_opt;
      k(i) *= factor;
      EXPECT_GT(ClosedLoopCost(a_z, b_z, q3, w.force, k, z0), optimal * (1 + 1e-6))
          << i << " " << factor;
    }
  }
}

TEST(Care, RefusesUnstabilizableSystem) {
  // an unstable mode the input cannot reach
  Eigen::MatrixXd a(2, 2), b(2, 1);
  a << 1, 0, 0, -1;
  b << 0, 1;
  auto sol = SolveCare(a, b, Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(1, 1));
  ASSERT_FALSE(sol.ok());
  EXPECT_NE(sol.error().why.find("stabilizable"), std::string::npos) << sol.error().message();
}

TEST(Care, RefusesIndefiniteR) {
  auto sol = SolveCare(Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Identity(1, 1),
                       Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Constant(1, 1, -1.0));
  ASSERT_FALSE(sol.ok());
  EXPECT_NE(sol.error().why.find("R is not positive definite"), std::string::npos);
}

TEST(Care, RefusesMismatchedSizes) {
  auto sol = SolveCare(Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(3, 1),
                       Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Identity(1, 1));
  ASSERT_FALSE(sol.ok());
  EXPECT_NE(sol.error().why.find("sizes disagree"), std::string::npos);
}

TEST(Lyapunov, SolvesStableSystem) {
  Eigen::MatrixXd f(3, 3);
  f << -1, 2, 0, 0, -3, 1, 0.5, 0, -2;
  Eigen::MatrixXd c(3, 3);
  c << 2, 0.1, 0, 0.1, 1, 0.3, 0, 0.3, 4;
  const Eigen::MatrixXd x = SolveLyapunov(f, c);
  EXPECT_LT((f.transpose() * x + x * f + c).cwiseAbs().maxCoeff(), 1e-12);
}

}  // namespace
}  // namespace tandem::models
