#include "tandem/control/stable_pd.h"

#include <Eigen/Cholesky>

#include "tandem/core/assert.h"

namespace tandem::control {
namespace {

Eigen::VectorXd OrZero(const Eigen::VectorXd& v, Eigen::Index n) {
  TANDEM_ASSERT(v.size() == 0 || v.size() == n, "optional vector must be empty or (nv)");
  return v.size() == 0 ? Eigen::VectorXd::Zero(n) : v;
}

Error StablePdError(const char* why) {
  return Error{"cannot compute stable PD torques", "control::StablePdTorques", why};
}

}  // namespace

Result<Eigen::VectorXd> StablePdTorques(const Eigen::MatrixXd& mass, const Eigen::VectorXd& bias,
                                        const Eigen::VectorXd& position_error,
                                        const Eigen::VectorXd& velocity,
                                        const Eigen::VectorXd& target_velocity,
                                        const Eigen::VectorXd& external, const Eigen::VectorXd& kp,
                                        const Eigen::VectorXd& kd, const StablePdOptions& options) {
  const Eigen::Index n = velocity.size();
  TANDEM_ASSERT(mass.rows() == n && mass.cols() == n, "mass matrix must be (nv x nv)");
  TANDEM_ASSERT(bias.size() == n && position_error.size() == n, "bias and error must be (nv)");
  TANDEM_ASSERT(kp.size() == n && kd.size() == n, "gains must be (nv)");
  TANDEM_ASSERT(options.dt > 0.0, "dt must be > 0");
  TANDEM_ASSERT((kp.array() >= 0).all() && (kd.array() >= 0).all(), "gains must be >= 0");
  const double dt = options.dt;
  const Eigen::VectorXd v_hat = OrZero(target_velocity, n);
  const Eigen::VectorXd tau_ext = OrZero(external, n);
  if (!mass.allFinite() || !bias.allFinite() || !position_error.allFinite() ||
      !velocity.allFinite() || !v_hat.allFinite() || !tau_ext.allFinite()) {
    return StablePdError("an input is not finite");
  }

  // spring at the predicted position q_n + dt q_dot_n: -K_p (dt q_dot - e)
  const Eigen::VectorXd spring = kp.cwiseProduct(position_error - dt * velocity);
  const Eigen::VectorXd damper = -kd.cwiseProduct(velocity - v_hat);

  // implicit acceleration: (M + K_d dt [+ K_p dt^2]) q_ddot = -C + spring + damper + tau_ext
  Eigen::MatrixXd lhs = mass;
  lhs.diagonal() += dt * kd;
  if (options.form == StablePdForm::kImplicitEuler) lhs.diagonal() += dt * dt * kp;
  const Eigen::LLT<Eigen::MatrixXd> llt(lhs);
  if (llt.info() != Eigen::Success) {
    return StablePdError("M + K_d dt is not positive definite");
  }
  const Eigen::VectorXd qdd = llt.solve(spring + damper + tau_ext - bias);

  // the torques at the predicted state
  Eigen::VectorXd tau = spring + damper - dt * kd.cwiseProduct(qdd);
  if (options.form == StablePdForm::kImplicitEuler) tau -= dt * dt * kp.cwiseProduct(qdd);
  if (!tau.allFinite()) return StablePdError("the torques are not finite");
  return tau;
}

Eigen::VectorXd ExplicitPdTorques(const Eigen::VectorXd& position_error,
                                  const Eigen::VectorXd& velocity,
                                  const Eigen::VectorXd& target_velocity, const Eigen::VectorXd& kp,
                                  const Eigen::VectorXd& kd) {
  const Eigen::Index n = velocity.size();
  TANDEM_ASSERT(position_error.size() == n && kp.size() == n && kd.size() == n,
                "PD inputs must be (nv)");
  return kp.cwiseProduct(position_error) - kd.cwiseProduct(velocity - OrZero(target_velocity, n));
}

}  // namespace tandem::control
