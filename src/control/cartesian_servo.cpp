#include "tandem/control/cartesian_servo.h"

#include <algorithm>
#include <cmath>

#include "tandem/core/assert.h"

namespace tandem::control {
namespace {

double ClampWeight(double y) {
  // NaN is a caller bug, not a weight: std::clamp would pass it through into the forces
  TANDEM_ASSERT(!std::isnan(y), "KD weight y is NaN");
  return std::clamp(y, 0.0, 1.0);
}

Vec3 Damping(DampingMode mode, double d, const Vec3& velocity, const Vec3& target_velocity) {
  const Vec3 damped =
      mode == DampingMode::kVelocityError ? Vec3(velocity - target_velocity) : velocity;
  return -d * damped;
}

}  // namespace

CartesianServoParams CartesianServoParamsForBody(double mass, double inertia,
                                                 const ServoTuning& tuning) {
  TANDEM_ASSERT(mass > 0.0 && inertia > 0.0, "mass and inertia must be > 0");
  TANDEM_ASSERT(tuning.frequency > 0.0 && tuning.damping_ratio >= 0.0, "bad servo tuning");
  TANDEM_ASSERT(tuning.max_acceleration > 0.0 && tuning.max_angular_acceleration > 0.0,
                "servo bounds must be > 0");
  const double w = 2.0 * kPi * tuning.frequency;
  CartesianServoParams p;
  p.k_p = mass * w * w;
  p.d_p = 2.0 * tuning.damping_ratio * mass * w;
  p.max_force = mass * tuning.max_acceleration;
  p.s = 2.0 * p.k_p / p.max_force;
  p.k_r = inertia * w * w;
  p.d_r = 2.0 * tuning.damping_ratio * inertia * w;
  p.max_torque = inertia * tuning.max_angular_acceleration;
  p.s_r = 2.0 * p.k_r / p.max_torque;
  p.form = tuning.form;
  p.damping = tuning.damping;
  return p;
}

Vec3 CartesianServoForce(const CartesianServoParams& params, const Vec3& target,
                         const Vec3& target_velocity, const Vec3& position, const Vec3& velocity,
                         double y) {
  const Vec3 spring =
      SaturatedSpring(target - position, params.k_p, params.max_force, params.s, params.form);
  return ClampWeight(y) * (spring + Damping(params.damping, params.d_p, velocity, target_velocity));
}

Vec3 OrientationServoTorque(const CartesianServoParams& params, const Quat& target,
                            const Vec3& target_angular_velocity, const Quat& rotation,
                            const Vec3& angular_velocity, double y) {
  if (!params.track_orientation) return Vec3::Zero();
  // world-frame error: the rotation taking the current orientation onto the target
  const Vec3 error = QuatToRotationVector(target * rotation.conjugate());
  const Vec3 spring =
      SaturatedSpring(error, params.k_r, params.max_torque, params.s_r, params.form);
  return ClampWeight(y) *
         (spring + Damping(params.damping, params.d_r, angular_velocity, target_angular_velocity));
}

Wrench CartesianServo(const CartesianServoParams& params, const BodyState& target,
                      const BodyState& current, double y) {
  return {CartesianServoForce(params, target.position_w, target.velocity_w, current.position_w,
                              current.velocity_w, y),
          OrientationServoTorque(params, target.rotation_w, target.angular_velocity_w,
                                 current.rotation_w, current.angular_velocity_w, y)};
}

}  // namespace tandem::control
