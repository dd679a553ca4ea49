#include "tandem/control/stable_pd.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <functional>

namespace tandem::control {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Joint-space dynamics M(q) q_ddot + C(q, q_dot) = tau of a small test system.
struct Dynamics {
  std::function<MatrixXd(const VectorXd& q)> mass;
  std::function<VectorXd(const VectorXd& q, const VectorXd& v)> bias;
};

// A point mass on a line, m [kg], optional gravity.
Dynamics PointMass(double m, double g = 0.0) {
  return {[m](const VectorXd&) { return MatrixXd::Constant(1, 1, m); },
          [m, g](const VectorXd&, const VectorXd&) { return VectorXd::Constant(1, m * g); }};
}

// A planar two-link arm, point masses m1, m2 [kg] at the ends of links l1, l2 [m], angles q1
// (from the horizontal) and q2 (relative); g [m/s^2] acts in the plane (0 for a horizontal arm).
Dynamics TwoLink(double m1, double m2, double l1, double l2, double g) {
  Dynamics d;
  d.mass = [=](const VectorXd& q) {
    const double c2 = std::cos(q[1]);
    MatrixXd m(2, 2);
    m(0, 0) = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2 * m2 * l1 * l2 * c2;
    m(0, 1) = m(1, 0) = m2 * l2 * l2 + m2 * l1 * l2 * c2;
    m(1, 1) = m2 * l2 * l2;
    return m;
  };
  d.bias = [=](const VectorXd& q, const VectorXd& v) {
    const double h = m2 * l1 * l2 * std::sin(q[1]);
    const double c1 = std::cos(q[0]), c12 = std::cos(q[0] + q[1]);
    VectorXd c(2);
    c[0] = -h * (2 * v[0] * v[1] + v[1] * v[1]) + (m1 + m2) * g * l1 * c1 + m2 * g * l2 * c12;
    c[1] = h * v[0] * v[0] + m2 * g * l2 * c12;
    return c;
  };
  return d;
}

enum class Controller { kExplicitPd, kTanLiuTurk, kImplicitEuler };
enum class DampingRule { kCritical, kKpDt };  // kd = 2 sqrt(kp M_ii), or kd = kp dt (Tan et al.)

struct SimResult {
  bool stable = false;
  VectorXd final_error;
};

// Holds q_hat from an initial error e0 at rest for `steps` steps of semi-implicit Euler
// (MuJoCo's integrator: v += dt a, then q += dt v). Stable: the largest error over the last
// tenth of the run is below the largest over the first tenth, and never blows up.
SimResult Simulate(const Dynamics& sys, const VectorXd& q_hat, const VectorXd& e0, double kp_scalar,
                   Controller controller, DampingRule rule, double dt, int steps = 4000) {
  const Eigen::Index n = q_hat.size();
  const VectorXd kp = VectorXd::Constant(n, kp_scalar);
  const VectorXd m_diag = sys.mass(q_hat).diagonal();
  const VectorXd kd = rule == DampingRule::kCritical
                          ? VectorXd(2.0 * (kp.array() * m_diag.array()).sqrt())
                          : VectorXd(kp * dt);
  VectorXd q = q_hat - e0, v = VectorXd::Zero(n);
  const int window = steps / 10;
  double first = 0, last = 0;
  const double blow_up = 1e3 * e0.norm();
  for (int i = 0; i < steps; ++i) {
    const MatrixXd m = sys.mass(q);
    const VectorXd c = sys.bias(q, v);
    const VectorXd e = q_hat - q;
    VectorXd tau;
    if (controller == Controller::kExplicitPd) {
      tau = ExplicitPdTorques(e, v, {}, kp, kd);
    } else {
      const auto form = controller == Controller::kTanLiuTurk ? StablePdForm::kTanLiuTurk
                                                              : StablePdForm::kImplicitEuler;
      auto r = StablePdTorques(m, c, e, v, {}, {}, kp, kd, {.dt = dt, .form = form});
      if (!r.ok()) return {};
      tau = *r;
    }
    v += dt * m.ldlt().solve(tau - c);
    q += dt * v;
    const double err = (q_hat - q).norm();
    if (!std::isfinite(err) || err > blow_up) return {};
    if (i < window) first = std::max(first, err);
    if (i >= steps - window) last = std::max(last, err);
    // settled to nothing: stable, no need to run on (keeps the bisections fast)
    if (i >= window && err < 1e-9 * e0.norm()) return {true, q_hat - q};
  }
  return {last < first, q_hat - q};
}

// Largest kp [N/m or N m/rad] that Simulate finds stable, by bisection on log10 kp in [0, 12].
double LargestStableGain(const Dynamics& sys, const VectorXd& q_hat, const VectorXd& e0,
                         Controller controller, DampingRule rule, double dt) {
  double lo = 0, hi = 12;
  if (Simulate(sys, q_hat, e0, std::pow(10.0, hi), controller, rule, dt).stable) {
    return std::pow(10.0, hi);
  }
  for (int i = 0; i < 16; ++i) {  // 12 / 2^16 decades: 0.04 %
    const double mid = 0.5 * (lo + hi);
    (Simulate(sys, q_hat, e0, std::pow(10.0, mid), controller, rule, dt).stable ? lo : hi) = mid;
  }
  return std::pow(10.0, lo);
}

VectorXd Vec(std::initializer_list<double> v) {
  VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

// The largest stable gains of the three controllers on a system, for one damping rule and step.
struct Limits {
  double explicit_pd, tan_liu_turk, implicit_euler;
};
Limits MeasureLimits(const Dynamics& sys, const VectorXd& q_hat, const VectorXd& e0,
                     DampingRule rule, double dt) {
  return {LargestStableGain(sys, q_hat, e0, Controller::kExplicitPd, rule, dt),
          LargestStableGain(sys, q_hat, e0, Controller::kTanLiuTurk, rule, dt),
          LargestStableGain(sys, q_hat, e0, Controller::kImplicitEuler, rule, dt)};
}

const char* Name(DampingRule rule) {
  return rule == DampingRule::kCritical ? "kd=2sqrt(kp M_ii)" : "kd=kp dt";
}

TEST(StablePd, OneDofPointMassMatchesTheClosedForm) {
  // 1 kg point mass held at 0 from 1 cm, semi-implicit Euler. With u = kp dt^2 / m, the Jury
  // test on the 2x2 step matrix gives, for kd = 2 sqrt(kp m): explicit PD stable iff
  // u < (2 sqrt 2 - 2)^2 = 0.686, Tan et al. iff u < 4; for kd = kp dt: u < 4/3 and u < 4.
  // The implicit-Euler form is stable for every gain.
  const Dynamics sys = PointMass(1.0);
  for (DampingRule rule : {DampingRule::kCritical, DampingRule::kKpDt}) {
    for (double dt : {1e-3, 1e-2}) {
      const Limits l = MeasureLimits(sys, Vec({0}), Vec({0.01}), rule, dt);
      std::printf("1 kg point mass   %-18s dt=%5.3f s  explicit %.4g  Tan %.4g  implicit %.4g\n",
                  Name(rule), dt, l.explicit_pd, l.tan_liu_turk, l.implicit_euler);
      const double unit = 1.0 / (dt * dt);  // m / dt^2
      const double pd =
          rule == DampingRule::kCritical ? std::pow(2 * std::sqrt(2.0) - 2, 2) : 4.0 / 3.0;
      EXPECT_NEAR(l.explicit_pd / unit, pd, 0.01 * pd) << Name(rule) << " dt=" << dt;
      EXPECT_NEAR(l.tan_liu_turk / unit, 4.0, 0.04) << Name(rule) << " dt=" << dt;
      EXPECT_EQ(l.implicit_euler, 1e12) << Name(rule) << " dt=" << dt;
    }
  }
}

TEST(StablePd, TwoLinkArmStiffGainsWhereExplicitPdDiverges) {
  // horizontal planar arm (no gravity: stability is about the linearised loop), 1 kg at the
  // end of each 0.5 m link, held at (0.3, 0.8) rad from 0.01 rad off
  const Dynamics sys = TwoLink(1.0, 1.0, 0.5, 0.5, 0.0);
  const VectorXd q_hat = Vec({0.3, 0.8}), e0 = Vec({0.01, -0.01});
  for (DampingRule rule : {DampingRule::kCritical, DampingRule::kKpDt}) {
    for (double dt : {1e-3, 1e-2}) {
      const Limits l = MeasureLimits(sys, q_hat, e0, rule, dt);
      std::printf("2-link arm        %-18s dt=%5.3f s  explicit %.4g  Tan %.4g  implicit %.4g\n",
                  Name(rule), dt, l.explicit_pd, l.tan_liu_turk, l.implicit_euler);
      EXPECT_GT(l.tan_liu_turk, 3.0 * l.explicit_pd) << Name(rule) << " dt=" << dt;
      EXPECT_EQ(l.implicit_euler, 1e12) << Name(rule) << " dt=" << dt;
      // at twice the explicit limit: explicit PD diverges, stable PD settles
      const double kp = 2.0 * l.explicit_pd;
      EXPECT_FALSE(Simulate(sys, q_hat, e0, kp, Controller::kExplicitPd, rule, dt).stable);
      const SimResult spd = Simulate(sys, q_hat, e0, kp, Controller::kTanLiuTurk, rule, dt);
      EXPECT_TRUE(spd.stable) << Name(rule) << " dt=" << dt;
      EXPECT_LT(spd.final_error.norm(), 1e-6) << Name(rule) << " dt=" << dt;
    }
  }
}

TEST(StablePd, HoldsATwoLinkArmAgainstGravityUsingTheBias) {
  // vertical arm at 1 kHz with a gain five times explicit PD's limit: the bias C (gravity)
  // enters the predicted acceleration, and the arm settles with the static sag e = G(q) / kp
  const Dynamics sys = TwoLink(1.0, 1.0, 0.5, 0.5, 9.81);
  const VectorXd q_hat = Vec({0.3, 0.8}), e0 = Vec({0.05, -0.05});
  const double kp = 2e5;
  EXPECT_FALSE(
      Simulate(sys, q_hat, e0, kp, Controller::kExplicitPd, DampingRule::kCritical, 1e-3).stable);
  const SimResult spd =
      Simulate(sys, q_hat, e0, kp, Controller::kTanLiuTurk, DampingRule::kCritical, 1e-3);
  ASSERT_TRUE(spd.final_error.allFinite());
  const VectorXd sag = sys.bias(q_hat, VectorXd::Zero(2)) / kp;
  EXPECT_TRUE(spd.final_error.isApprox(sag, 0.01))
      << spd.final_error.transpose() << " vs " << sag.transpose();
}

TEST(StablePd, ZeroGainDofsGetZeroTorque) {
  // a free root (gains 0) coupled to an actuated joint: root torque exactly zero
  MatrixXd m(2, 2);
  m << 3.0, 0.4, 0.4, 1.0;
  const auto r = StablePdTorques(m, Vec({1.0, -2.0}), Vec({0.2, 0.1}), Vec({0.5, -0.3}), {}, {},
                                 Vec({0, 200}), Vec({0, 20}), {.dt = 0.01});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)[0], 0.0);
  EXPECT_NE((*r)[1], 0.0);
}

TEST(StablePd, ZeroStepIsExplicitPd) {
  // as dt -> 0 the prediction vanishes and SPD is PD
  MatrixXd m(2, 2);
  m << 2.0, 0.3, 0.3, 1.0;
  const VectorXd e = Vec({0.1, -0.2}), v = Vec({0.4, 0.3}), kp = Vec({300, 100}),
                 kd = Vec({30, 10});
  const auto r = StablePdTorques(m, Vec({1, 1}), e, v, Vec({0.1, 0}), {}, kp, kd, {.dt = 1e-12});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->isApprox(ExplicitPdTorques(e, v, Vec({0.1, 0}), kp, kd), 1e-9));
}

TEST(StablePd, ReportsBadInputInsteadOfNaN) {
  MatrixXd bad(1, 1);
  bad << -1.0;  // not positive definite
  auto r = StablePdTorques(bad, Vec({0}), Vec({0.1}), Vec({0}), {}, {}, Vec({10}), Vec({0}));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().why.find("positive definite"), std::string::npos);
  r = StablePdTorques(MatrixXd::Identity(1, 1), Vec({NAN}), Vec({0.1}), Vec({0}), {}, {}, Vec({10}),
                      Vec({1}));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().why.find("not finite"), std::string::npos);
}

}  // namespace
}  // namespace tandem::control
