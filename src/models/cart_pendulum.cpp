#include "tandem/models/cart_pendulum.h"

#include <cmath>

namespace tandem::models {

double CartPendulumState::MassPosition(const CartPendulumParams& p) const {
  return position + p.length * std::sin(angle);
}

double CartPendulumState::MassVelocity(const CartPendulumParams& p) const {
  return velocity + p.length * angular_velocity * std::cos(angle);
}

CartPendulumState CartPendulumDerivative(const CartPendulumParams& p, const CartPendulumState& s,
                                         double force) {
  const double big_m = p.cart_mass;
  const double m = p.pendulum_mass;
  const double l = p.length;
  const double sin_phi = std::sin(s.angle);
  const double cos_phi = std::cos(s.angle);
  // eliminate φ̈ from the two Lagrange equations:
  // ẍ = (u + m sin φ (l φ̇² − g cos φ)) / (M + m sin² φ)
  const double x_acc =
      (force + m * sin_phi * (l * s.angular_velocity * s.angular_velocity - p.gravity * cos_phi)) /
      (big_m + m * sin_phi * sin_phi);
  // l φ̈ = g sin φ − cos φ ẍ
  const double phi_acc = (p.gravity * sin_phi - cos_phi * x_acc) / l;
  return {.position = s.velocity,
          .velocity = x_acc,
          .angle = s.angular_velocity,
          .angular_velocity = phi_acc};
}

namespace {

// One classical Runge-Kutta step of ṡ = derivative(s) with u held constant.
template <typename Derivative>
void StepRk4(const CartPendulumParams& p, double force, double dt, CartPendulumState& s,
             Derivative&& derivative) {
  const auto add = [](const CartPendulumState& a, const CartPendulumState& d, double h) {
    return CartPendulumState{a.position + h * d.position, a.velocity + h * d.velocity,
                             a.angle + h * d.angle, a.angular_velocity + h * d.angular_velocity};
  };
  const CartPendulumState k1 = derivative(p, s, force);
  const CartPendulumState k2 = derivative(p, add(s, k1, 0.5 * dt), force);
  const CartPendulumState k3 = derivative(p, add(s, k2, 0.5 * dt), force);
  const CartPendulumState k4 = derivative(p, add(s, k3, dt), force);
  const double h = dt / 6.0;
  s.position += h * (k1.position + 2 * k2.position + 2 * k3.position + k4.position);
  s.velocity += h * (k1.velocity + 2 * k2.velocity + 2 * k3.velocity + k4.velocity);
  s.angle += h * (k1.angle + 2 * k2.angle + 2 * k3.angle + k4.angle);
  s.angular_velocity += h * (k1.angular_velocity + 2 * k2.angular_velocity +
                             2 * k3.angular_velocity + k4.angular_velocity);
}

}  // namespace

void StepCartPendulum(const CartPendulumParams& p, double force, double dt, CartPendulumState& s) {
  StepRk4(p, force, dt, s, CartPendulumDerivative);
}

CartPendulumState LinearCartPendulumDerivative(const CartPendulumParams& p,
                                               const CartPendulumState& s, double force) {
  // rows 2 and 4 of A s + B u (cart_pendulum.h)
  const double big_m = p.cart_mass;
  const double m = p.pendulum_mass;
  return {.position = s.velocity,
          .velocity = (force - m * p.gravity * s.angle) / big_m,
          .angle = s.angular_velocity,
          .angular_velocity = ((big_m + m) * p.gravity * s.angle - force) / (big_m * p.length)};
}

void StepLinearCartPendulum(const CartPendulumParams& p, double force, double dt,
                            CartPendulumState& s) {
  StepRk4(p, force, dt, s, LinearCartPendulumDerivative);
}

LinearCartPendulum LinearizeCartPendulum(const CartPendulumParams& p) {
  const double big_m = p.cart_mass;
  const double m = p.pendulum_mass;
  const double l = p.length;
  LinearCartPendulum lin;
  lin.a.setZero();
  lin.a(0, 1) = 1.0;
  lin.a(1, 2) = -m * p.gravity / big_m;
  lin.a(2, 3) = 1.0;
  lin.a(3, 2) = (big_m + m) * p.gravity / (big_m * l);
  lin.b << 0.0, 1.0 / big_m, 0.0, -1.0 / (big_m * l);
  return lin;
}

}  // namespace tandem::models
