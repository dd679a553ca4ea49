// Balance of an inverted pendulum on a cart by LQR with a velocity reference (Eq. 3 of
// coupled-inverted-pendulum.txt, after Kwon and Hodgins 2010).
//
// The cart position never enters the dynamics, so the regulator is designed on the velocity
// subsystem z = (ẋ, φ, φ̇), whose linearization is the lower-right 3 x 3 block of A and the lower
// three rows of B (cart_pendulum.h). The control is
//   u = −K (z − ẑ),  ẑ = (x̂̇, 0, 0)                                         (Eq. 3)
// which the paper writes u = K(ẋ − x̂̇) with K's sign folded in: the cart is driven until it moves
// at the desired velocity with the pendulum upright, the one equilibrium with u = 0 at that speed.
#pragma once

#include <Eigen/Core>

#include "tandem/core/error.h"
#include "tandem/models/cart_pendulum.h"

namespace tandem::models {

// LQR weights on z = (ẋ, φ, φ̇) and u:
//   zᵀ Q z = q_v ẋ² + q_c (ẋ + l φ̇)² + q_φ φ² + q_ω φ̇²,   R = r.
// The cart velocity alone cannot be made fast: the force-to-cart transfer function has zeros at
// ±sqrt(g/l), and cheap-control LQR poles go to the mirrored zero, a 1/sqrt(g/l) ≈ 0.3 s time
// constant. The point mass's velocity ẋ + l φ̇ (linearized) has no finite zeros, so weighting it
// (q_c, our departure from a pure cart-velocity weight) gives a regulator that moves the centre
// of mass within about 0.1-0.2 s, which the CIPC needs to follow human COM trajectories.
struct BalanceWeights {
  double velocity = 0.01;         // q_v on (ẋ − x̂̇)² [1/(m/s)²]
  double mass_velocity = 10.0;    // q_c on the point mass's velocity error [1/(m/s)²]
  double angle = 0.1;             // q_φ on φ² [1/rad²]
  double angular_velocity = 0.1;  // q_ω on φ̇² [1/(rad/s)²]
  double force = 1e-5;            // r on u² [1/N²] > 0
};

// Q (3 x 3) of the weights above for pendulum length l.
Eigen::Matrix3d BalanceStateWeight(const CartPendulumParams& p, const BalanceWeights& w);

struct BalanceController {
  Eigen::RowVector3d k = Eigen::RowVector3d::Zero();  // K on (ẋ − x̂̇, φ, φ̇) [N s/m, N/rad, N s/rad]
  double care_residual = 0;                           // of the Riccati solve behind K
  double closed_loop_abscissa = 0;  // largest real part of eig(A_z − B_z K) [1/s], < 0
};

// The velocity subsystem's linearization: A_z (3 x 3) and B_z (3 x 1) on z = (ẋ, φ, φ̇).
void VelocitySubsystem(const CartPendulumParams& p, Eigen::Matrix3d& a_z, Eigen::Vector3d& b_z);

// Designs K by LQR on the velocity subsystem. Fails if the parameters or weights are not
// positive, or the Riccati solve fails.
Result<BalanceController> DesignBalanceController(const CartPendulumParams& p,
                                                  const BalanceWeights& w = {});

// [N] The cart force of Eq. 3 for a desired cart velocity x̂̇ [m/s].
double BalanceForce(const BalanceController& c, const CartPendulumState& s,
                    double desired_velocity);

}  // namespace tandem::models
