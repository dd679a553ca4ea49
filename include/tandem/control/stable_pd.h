// Stable proportional-derivative control in generalized coordinates: Tan, Liu and Turk (2011),
// "Stable Proportional-Derivative Controllers", IEEE Computer Graphics and Applications 31(4).
//
// An explicit PD torque uses the state at step n, so a stiff gain overshoots within one step and
// the loop diverges once k dt^2 / m is of order one. Stable PD evaluates the spring at the
// predicted next position and the damper at the predicted next velocity:
//
//   tau = -K_p (q_n + dt q_dot_n - q_hat_{n+1}) - K_d (q_dot_n + dt q_ddot_n - q_hat_dot_{n+1})
//   (M + K_d dt) q_ddot_n = -C - K_p (q_n + dt q_dot_n - q_hat_{n+1}) - K_d (q_dot_n - q_hat_dot)
//                           + tau_ext
//
// (kTanLiuTurk, as in the paper, with the damper on the velocity error). kImplicitEuler also
// puts the spring at the position the integrator will actually reach, q_n + dt q_dot_{n+1}:
//
//   tau = -K_p (q_n + dt q_dot_n + dt^2 q_ddot_n - q_hat) - K_d (q_dot_n + dt q_ddot_n - q_hat_dot)
//   (M + K_d dt + K_p dt^2) q_ddot_n = (same right-hand side)
//
// which is backward Euler on the spring-damper, stable for every gain with a semi-implicit
// (symplectic) Euler integrator such as MuJoCo's; kTanLiuTurk is not unconditionally stable
// there (docs/kd-control.md has the measured limits). Positions enter only through the error
// e = q_hat_{n+1} - q_n, computed per joint (BallJointError, HingeJointError in joint_tracker.h),
// so ball joints work in their tangent space: q_n + dt q_dot_n - q_hat = dt q_dot_n - e.
//
// The physics module supplies M and C: in MuJoCo, M from mj_fullM(m, M, d->qM) and C =
// d->qfrc_bias (Coriolis, centrifugal and gravity), both after mj_forward or the position and
// velocity stages; tau_ext is whatever else is applied this step (passive forces, the Cartesian
// servo's generalized forces) if the caller wants it predicted. The free root's six dofs get
// K_p = K_d = 0, which makes their torque exactly zero while keeping their coupling in M.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "tandem/core/error.h"

namespace tandem::control {

enum class StablePdForm : std::uint8_t {
  kTanLiuTurk,     // Tan, Liu and Turk (2011): spring at q_n + dt q_dot_n
  kImplicitEuler,  // spring at q_n + dt q_dot_{n+1}: unconditionally stable with symplectic Euler
};

struct StablePdOptions {
  double dt = 0.001;  // [s] > 0 the physics step the torque will be applied for
  StablePdForm form = StablePdForm::kTanLiuTurk;
};

// Stable-PD generalized forces tau (nv) for one step.
//   mass            M (nv x nv), symmetric positive definite joint-space inertia
//   bias            C (nv), M q_ddot + C = tau + tau_ext
//   position_error  e = q_hat_{n+1} - q_n (nv) [rad] or [m], per joint in joint coordinates
//   velocity        q_dot_n (nv)
//   target_velocity q_hat_dot_{n+1} (nv), or empty for zero
//   external        tau_ext (nv) other generalized forces of this step, or empty for zero
//   kp, kd          diagonal gains (nv), >= 0 [N m/rad], [N m s/rad] (or [N/m], [N s/m])
// Sizes must agree (asserted). Returns an Error, never NaN, if an input is not finite or
// M + K_d dt is not positive definite (a broken mass matrix from a diverged simulation).
[[nodiscard]] Result<Eigen::VectorXd> StablePdTorques(
    const Eigen::MatrixXd& mass, const Eigen::VectorXd& bias, const Eigen::VectorXd& position_error,
    const Eigen::VectorXd& velocity, const Eigen::VectorXd& target_velocity,
    const Eigen::VectorXd& external, const Eigen::VectorXd& kp, const Eigen::VectorXd& kd,
    const StablePdOptions& options = {});

// The explicit PD baseline: tau = K_p e - K_d (q_dot - q_hat_dot) (nv); target_velocity may be
// empty for zero.
Eigen::VectorXd ExplicitPdTorques(const Eigen::VectorXd& position_error,
                                  const Eigen::VectorXd& velocity,
                                  const Eigen::VectorXd& target_velocity, const Eigen::VectorXd& kp,
                                  const Eigen::VectorXd& kd);

}  // namespace tandem::control
