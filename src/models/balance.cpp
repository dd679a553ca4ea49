#include "tandem/models/balance.h"

#include <fmt/format.h>

#include "tandem/models/lqr.h"

namespace tandem::models {

void VelocitySubsystem(const CartPendulumParams& p, Eigen::Matrix3d& a_z, Eigen::Vector3d& b_z) {
  const LinearCartPendulum lin = LinearizeCartPendulum(p);
  a_z = lin.a.bottomRightCorner<3, 3>();
  b_z = lin.b.tail<3>();
}

Eigen::Matrix3d BalanceStateWeight(const CartPendulumParams& p, const BalanceWeights& w) {
  const Eigen::Vector3d c(1.0, 0.0, p.length);  // linearized point-mass velocity ẋ + l φ̇
  Eigen::Matrix3d q = w.mass_velocity * c * c.transpose();
  q.diagonal() += Eigen::Vector3d(w.velocity, w.angle, w.angular_velocity);
  return q;
}

Result<BalanceController> DesignBalanceController(const CartPendulumParams& p,
                                                  const BalanceWeights& w) {
  const auto bad = [](std::string field, double value) {
    return Error{.what = "cannot design the balance controller",
                 .where = field,
                 .why = fmt::format("must be > 0, is {}", value)};
  };
  if (!(p.cart_mass > 0)) return bad("cart_mass", p.cart_mass);
  if (!(p.pendulum_mass > 0)) return bad("pendulum_mass", p.pendulum_mass);
  if (!(p.length > 0)) return bad("length", p.length);
  if (!(p.gravity > 0)) return bad("gravity", p.gravity);
  if (!(w.force > 0)) return bad("force weight", w.force);
  if (!(w.velocity >= 0) || !(w.mass_velocity >= 0) || !(w.angle >= 0) ||
      !(w.angular_velocity >= 0)) {
    return Error{.what = "cannot design the balance controller",
                 .where = "weights",
                 .why = "state weights must be >= 0"};
  }
  Eigen::Matrix3d a_z;
  Eigen::Vector3d b_z;
  VelocitySubsystem(p, a_z, b_z);
  const Eigen::MatrixXd q = BalanceStateWeight(p, w);
  auto care = SolveCare(a_z, b_z, q, Eigen::MatrixXd::Constant(1, 1, w.force));
  if (!care) return care.error();
  BalanceController c;
  c.k = care->k.row(0);
  c.care_residual = care->residual;
  c.closed_loop_abscissa = SpectralAbscissa(a_z - b_z * c.k);
  return c;
}

double BalanceForce(const BalanceController& c, const CartPendulumState& s,
                    double desired_velocity) {
  // u = −K (z − ẑ), ẑ = (x̂̇, 0, 0)  (Eq. 3)
  return -(c.k(0) * (s.velocity - desired_velocity) + c.k(1) * s.angle +
           c.k(2) * s.angular_velocity);
}

}  // namespace tandem::models
