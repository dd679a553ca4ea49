#include "tandem/control/joint_tracker.h"

#include <algorithm>
#include <cmath>

#include "tandem/core/assert.h"

namespace tandem::control {
namespace {

double SpringLimit(const JointTrackerParams& params, double strength) {
  return std::min(params.max_torque, strength);
}

}  // namespace

JointTrackerParams ScaledForStrength(const JointTrackerParams& params, double strength) {
  TANDEM_ASSERT(strength >= 0.0 && params.reference_strength > 0.0, "strength must be >= 0");
  const double f = strength / params.reference_strength;
  JointTrackerParams scaled = params;
  scaled.k_q *= f;
  scaled.d_q *= f;
  if (std::isfinite(scaled.max_torque)) scaled.max_torque *= f;  // inf * 0 would be NaN
  return scaled;
}

double WrapAngle(double angle) {
  if (angle > -kPi && angle <= kPi) return angle;  // the usual case, without a division
  // remainder gives [-pi, pi]; move the -pi end over to +pi
  double r = std::remainder(angle, 2.0 * kPi);
  if (r <= -kPi) r += 2.0 * kPi;
  return r;
}

Vec3 BallJointError(const Quat& current, const Quat& target) {
  // q_hat = q q_rel, so q_rel rotates in the child frame of the current pose
  return QuatToRotationVector(current.conjugate() * target);
}

double HingeJointError(double current, double target) { return WrapAngle(target - current); }

double HingeAngle(const Quat& rotation, const Vec3& axis) {
  // twist about the axis: the quaternion (w, (v.a) a) normalised has angle 2 atan2(v.a, w)
  return WrapAngle(2.0 * std::atan2(rotation.vec().dot(axis), rotation.w()));
}

Vec3 BallJointTorque(const JointTrackerParams& params, const Quat& current,
                     const Vec3& angular_velocity, const Quat& target,
                     const Vec3& target_angular_velocity, double strength) {
  TANDEM_ASSERT(strength >= 0.0, "joint strength must be >= 0");
  if (strength == 0.0) return Vec3::Zero();
  const Vec3 spring = SaturatedSpring(BallJointError(current, target), params.k_q,
                                      SpringLimit(params, strength), params.s, params.form);
  const Vec3 damped = params.damping == DampingMode::kVelocityError
                          ? Vec3(angular_velocity - target_angular_velocity)
                          : angular_velocity;
  const Vec3 damping = -params.d_q * damped;
  Vec3 tau = spring + damping;
  // clamp the magnitude, keeping the direction
  const double norm = tau.norm();
  if (norm > strength) tau *= strength / norm;
  return tau;
}

double HingeJointTorque(const JointTrackerParams& params, double angle, double velocity,
                        double target_angle, double target_velocity, double strength) {
  TANDEM_ASSERT(strength >= 0.0, "joint strength must be >= 0");
  if (strength == 0.0) return 0.0;
  const double spring = SaturatedSpring(HingeJointError(angle, target_angle), params.k_q,
                                        SpringLimit(params, strength), params.s, params.form);
  const double damping = params.damping == DampingMode::kVelocityError
                             ? -params.d_q * (velocity - target_velocity)
                             : -params.d_q * velocity;
  return std::clamp(spring + damping, -strength, strength);
}

}  // namespace tandem::control
