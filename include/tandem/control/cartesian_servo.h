// The Cartesian servo of the KD controller (Eq. 5): the force f_K that makes a simulated body
// follow its kinematic target, scaled by the body's KD weight y in [0, 1].
//
//   f_K = y [ spring(p_hat - p) - d_p (p_dot - p_hat_dot) ]        (Eq. 5; see saturation.h)
//   t_K = y [ spring_r(log(q_hat q^-1)) - d_r (w - w_hat) ]         (our orientation servo)
//
// Departures from the paper (docs/kd-control.md has the reasons and measurements):
// - the spring saturates in magnitude (SaturationForm::kBounded) by default;
// - damping acts on the velocity error by default (DampingMode::kVelocityError). Eq. 5 damps the
//   absolute velocity, -d_p p_dot, which lags any moving target by d_p |p_hat_dot| / k_p (6 cm for
//   the defaults at 1 m/s) and so cannot reach the 2 cm tracking the issue asks for;
// - an orientation servo, because y = 1 must behave kinematically and a position servo at the
//   centre of mass leaves the body free to spin about it (the joint tracker's torques are
//   internal and cannot hold a root body's orientation). Turn it off with track_orientation.
//
// Everything here is world frame. The position is the body's centre of mass, so the force makes
// no torque about it (MuJoCo's xfrc_applied acts at the centre of mass).
#pragma once

#include <cstdint>

#include "tandem/control/saturation.h"
#include "tandem/core/math.h"

namespace tandem::control {

enum class DampingMode : std::uint8_t {
  kAbsoluteVelocity,  // -d v: Eq. 5/7 as written; drags against the target's own motion
  kVelocityError,     // -d (v - v_hat): critically damped tracking of a moving target
};

// Gains of one body's servo. The defaults are for a 10 kg segment (a thigh of a 70 kg adult) at a
// 1 kHz physics step: 5 Hz natural frequency, damping ratio 1, at most 100 m/s^2 (1000 N) and
// 1000 rad/s^2 (150 N m). The static sag under its own weight is m g / k_p = 1 cm, well inside
// the 2 cm tracking budget, and the force bound is 10x the segment's weight, so gravity and
// ordinary contact forces cannot dominate at y = 1. Lighter segments need proportionally
// smaller gains (a hand keeps the same response with 1/20 of them, and the orientation damping of
// a 10 kg segment is explicitly unstable on a hand at 1 kHz): use CartesianServoParamsForBody.
struct CartesianServoParams {
  // linear servo, Eq. 5
  double k_p = 1.0e4;        // [N/m] 1e2..1e5; kBounded: stiffness at zero error
  double d_p = 630.0;        // [N s/m] 0..2e3; critical damping is 2 sqrt(k_p m)
  double max_force = 1.0e3;  // [N] > 0, kBounded only: |spring| < max_force
  double s = 20.0;           // [1/m] >= 0, kPaper only: Eq. 6 rate (default 2 k_p / max_force)
  // orientation servo (ours)
  bool track_orientation = true;
  double k_r = 150.0;         // [N m/rad] 0..1e3; kBounded: stiffness at zero error
  double d_r = 9.5;           // [N m s/rad] 0..50; critical damping is 2 sqrt(k_r I)
  double max_torque = 150.0;  // [N m] > 0, kBounded only
  double s_r = 2.0;           // [1/rad] >= 0, kPaper only
  SaturationForm form = SaturationForm::kBounded;
  DampingMode damping = DampingMode::kVelocityError;
};

// Physically meaningful servo settings, turned into gains per body by
// CartesianServoParamsForBody (the same response on every body whatever its mass).
struct ServoTuning {
  double frequency = 5.0;                    // [Hz] > 0 natural frequency, 1..15
  double damping_ratio = 1.0;                // >= 0, 1 = critical
  double max_acceleration = 100.0;           // [m/s^2] > 0: max_force = m * this
  double max_angular_acceleration = 1000.0;  // [rad/s^2] > 0: max_torque = inertia * this
  SaturationForm form = SaturationForm::kBounded;
  DampingMode damping = DampingMode::kVelocityError;
};

// Gains giving a body of `mass` [kg] > 0 and representative principal moment of inertia
// `inertia` [kg m^2] > 0 about its centre of mass (the physics model has the real one) the
// response of `tuning`: k = m w^2, d = 2 zeta m w (w = 2 pi f), and likewise with the inertia;
// s and s_r are set to 2 k / k_max so a switch to kPaper keeps the same logistic curve.
// CartesianServoParamsForBody(10, 0.15) gives the defaults of CartesianServoParams to within 2 %.
CartesianServoParams CartesianServoParamsForBody(double mass, double inertia,
                                                 const ServoTuning& tuning = {});

// A body's kinematic state, world frame: the target (from FK of q_hat) or the simulated body.
// A target without known velocities leaves them zero, which makes kVelocityError damping the
// same as kAbsoluteVelocity.
struct BodyState {
  Vec3 position_w = Vec3::Zero();          // [m] centre of mass
  Quat rotation_w = Quat::Identity();      // body frame to world
  Vec3 velocity_w = Vec3::Zero();          // [m/s] of the centre of mass
  Vec3 angular_velocity_w = Vec3::Zero();  // [rad/s]
};

// A force at the centre of mass and a torque, world frame.
struct Wrench {
  Vec3 force_w = Vec3::Zero();   // [N]
  Vec3 torque_w = Vec3::Zero();  // [N m]
};

// Eq. 5: f_K [N] for a body at `position` [m] moving at `velocity` [m/s] towards `target`
// [m] moving at `target_velocity` [m/s] (used by kVelocityError only), scaled by the KD weight
// `y`, clamped to [0, 1]. Zero error gives zero spring force (no NaN).
Vec3 CartesianServoForce(const CartesianServoParams& params, const Vec3& target,
                         const Vec3& target_velocity, const Vec3& position, const Vec3& velocity,
                         double y);

// Orientation servo: the torque [N m], world frame, turning a body at `rotation` spinning at
// `angular_velocity` [rad/s] towards `target` spinning at `target_angular_velocity` [rad/s].
// The error is the rotation vector of target * rotation^-1 (world frame, the short way round,
// so q and -q are the same target), scaled by `y` clamped to [0, 1]. Zero if !track_orientation.
Vec3 OrientationServoTorque(const CartesianServoParams& params, const Quat& target,
                            const Vec3& target_angular_velocity, const Quat& rotation,
                            const Vec3& angular_velocity, double y);

// Both servos for one body.
Wrench CartesianServo(const CartesianServoParams& params, const BodyState& target,
                      const BodyState& current, double y);

}  // namespace tandem::control
