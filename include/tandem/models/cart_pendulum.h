// The inverted pendulum on a cart (IPC), one per horizontal axis: the reduced model a character's
// centre of mass rides on in the CIPC (coupled-inverted-pendulum.txt, Section 4.1-4.2).
//
// A cart of mass M slides without friction along one horizontal axis, pushed by a force u; a
// point mass m sits on a massless rod of length l hinged (unactuated) on the cart. The angle φ is
// measured from the upward vertical, positive when the mass is displaced towards +x, so the mass
// (the model's centre of mass) is at x + l sin φ, height l cos φ. SI units.
#pragma once

#include <Eigen/Core>

namespace tandem::models {

struct CartPendulumParams {
  double cart_mass = 10.0;      // M [kg] > 0
  double pendulum_mass = 60.0;  // m [kg] > 0
  double length = 1.0;          // l [m] > 0, hinge to point mass
  double gravity = 9.81;        // g [m/s^2] > 0
};

// The state along one axis, s = (x, ẋ, φ, φ̇).
struct CartPendulumState {
  double position = 0;          // x [m] of the cart
  double velocity = 0;          // ẋ [m/s]
  double angle = 0;             // φ [rad] from the upward vertical
  double angular_velocity = 0;  // φ̇ [rad/s]

  // [m] horizontal position of the point mass: x + l sin φ.
  double MassPosition(const CartPendulumParams& p) const;
  // [m/s] horizontal velocity of the point mass: ẋ + l φ̇ cos φ.
  double MassVelocity(const CartPendulumParams& p) const;
};

// Time derivative of the state under cart force u [N], from the exact (nonlinear) equations
//   (M + m) ẍ + m l cos φ φ̈ − m l sin φ φ̇² = u,   l φ̈ = g sin φ − cos φ ẍ.
CartPendulumState CartPendulumDerivative(const CartPendulumParams& p, const CartPendulumState& s,
                                         double force);

// Advances the state by dt [s] with u held constant (classical fourth-order Runge-Kutta).
void StepCartPendulum(const CartPendulumParams& p, double force, double dt, CartPendulumState& s);

// Time derivative under the linearization below (ṡ = A s + B u): the state-space model the paper
// simulates (Section 4.2) and the LQR is designed on.
CartPendulumState LinearCartPendulumDerivative(const CartPendulumParams& p,
                                               const CartPendulumState& s, double force);

// Advances the linearized model by dt [s] with u held constant (fourth-order Runge-Kutta).
void StepLinearCartPendulum(const CartPendulumParams& p, double force, double dt,
                            CartPendulumState& s);

// The linearization about the upright equilibrium (φ = 0, any x, ẋ): ṡ = A s + B u with
//   A = [0 1 0 0; 0 0 −mg/M 0; 0 0 0 1; 0 0 (M+m)g/(Ml) 0],  B = [0; 1/M; 0; −1/(Ml)].
struct LinearCartPendulum {
  Eigen::Matrix4d a;  // A (4 x 4) on s = (x, ẋ, φ, φ̇)
  Eigen::Vector4d b;  // B (4 x 1)
};
LinearCartPendulum LinearizeCartPendulum(const CartPendulumParams& p);

}  // namespace tandem::models
