// The joint tracker of the KD controller (Eq. 7): joint torques towards the target pose q_hat,
// clamped to each joint's strength.
//
//   tau = spring(e) - d_q (q_dot - q_hat_dot)                        (Eq. 7; saturation.h)
//
// Frames and error definitions follow MuJoCo's joint coordinates, so the output can be written to
// qfrc_applied as is:
// - ball joint: q is the child body's rotation relative to its parent (child -> parent) and the
//   velocity is the child's angular velocity relative to the parent, in the child frame (MuJoCo's
//   three ball dofs). The error is the rotation vector of q_rel = q^-1 q_hat, which is also in
//   the child frame (q_hat = q q_rel), so e, q_dot and tau share one frame. The short way round
//   is taken: q_hat and -q_hat give the same torque.
// - hinge joint: the angle about the hinge axis; the error is wrapped to (-pi, pi].
// Damping acts on the velocity error by default (Eq. 7 damps the absolute joint velocity; see
// cartesian_servo.h for why); pass a zero target velocity to get Eq. 7 exactly.
//
// Strength: the total torque (spring and damping) is clamped to the joint's strength [N m], in
// magnitude for a ball joint. In the bounded form the spring also saturates smoothly at
// min(max_torque, strength), so the clamp only bites on damping peaks.
#pragma once

#include <limits>

#include "tandem/control/cartesian_servo.h"
#include "tandem/control/saturation.h"
#include "tandem/core/math.h"

namespace tandem::control {

// Gains of one joint. The defaults suit a joint of reference_strength (a shoulder of a 70 kg
// adult: 100 N m, about 0.4 kg m^2 of arm inertia) at a 1 kHz step; ScaledForStrength
// gives the gains of other joints in proportion to their strength, which keeps a wrist (20 N m,
// ~0.004 kg m^2) stable: d_q = 20 on a wrist would be explicitly unstable at 1 kHz
// (d dt / I = 5 > 2), 4 is not.
struct JointTrackerParams {
  double k_q = 300.0;  // [N m/rad] 10..2000; kBounded: stiffness at zero error
  double d_q = 20.0;   // [N m s/rad] 0..200
  // [N m] > 0, kBounded only: saturation level of the spring, capped at the joint strength
  double max_torque = std::numeric_limits<double>::infinity();
  double s = 6.0;                   // [1/rad] >= 0, kPaper only: Eq. 6 rate
  double reference_strength = 100;  // [N m] > 0, the strength these gains are meant for
  SaturationForm form = SaturationForm::kBounded;
  DampingMode damping = DampingMode::kVelocityError;
};

// `params` with k_q, d_q and max_torque scaled by strength / reference_strength (strength >= 0).
JointTrackerParams ScaledForStrength(const JointTrackerParams& params, double strength);

// [rad] Wraps an angle to (-pi, pi].
double WrapAngle(double angle);

// [rad] Ball-joint error, child frame: the rotation vector of q^-1 q_hat, angle in [0, pi].
// `current` and `target` are unit quaternions (child -> parent); q and -q are the same rotation.
Vec3 BallJointError(const Quat& current, const Quat& target);

// [rad] Hinge error target - current wrapped to (-pi, pi].
double HingeJointError(double current, double target);

// [rad] Hinge angle of a local rotation about a unit `axis` (child frame, MuJoCo's hinge axis):
// the twist of the swing-twist decomposition, in (-pi, pi]. For a rotation about `axis` itself
// this is its angle; it lets a mocap target (a quaternion per joint) drive a hinge.
double HingeAngle(const Quat& rotation, const Vec3& axis);

// Eq. 7 for a ball joint: torque [N m], child frame, with |tau| <= strength [N m] (>= 0, +inf for
// no limit). Velocities [rad/s] are child-frame angular velocities relative to the parent.
Vec3 BallJointTorque(const JointTrackerParams& params, const Quat& current,
                     const Vec3& angular_velocity, const Quat& target,
                     const Vec3& target_angular_velocity, double strength);

// Eq. 7 for a hinge: torque [N m] about the hinge axis, |tau| <= strength [N m] (>= 0).
double HingeJointTorque(const JointTrackerParams& params, double angle, double velocity,
                        double target_angle, double target_velocity, double strength);

}  // namespace tandem::control
