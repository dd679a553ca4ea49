#include "tandem/control/kd_controller.h"

#include <algorithm>
#include <cmath>

#include "tandem/control/stable_pd.h"

namespace tandem::control {
namespace {

// [kg m^2] transverse moment of a capsule-like segment about its centre of mass (a solid
// cylinder's, m (3 r^2 + L^2) / 12): the axis the servo mostly has to hold.
double TransverseInertia(const anim::Body& body) {
  const double length = (body.capsule_to - body.capsule_from).norm() + 2 * body.radius;
  return body.mass * (3 * body.radius * body.radius + length * length) / 12.0;
}

// [kg m^2] the smallest principal moment (about a capsule's long axis, m r^2 / 2): the axis on
// which a stiff or damped orientation servo goes unstable first.
double AxialInertia(const anim::Body& body) { return 0.5 * body.mass * body.radius * body.radius; }

// [m] an upper bound of the distance from a body's frame origin to any point of its geometry, so
// that bodies far above the ground skip the exact lowest-point test.
double Reach(const anim::Body& body) {
  double reach = std::max(body.capsule_from.norm(), body.capsule_to.norm()) + body.radius;
  if (body.box) reach = std::max(reach, body.box_center.norm() + body.box_half_extents.norm());
  return reach;
}

}  // namespace

bool IsSupport(const physics::ContactSide& other, const physics::WorldSpec& spec) {
  if (other.kind == physics::ContactSide::Kind::kGround) return true;
  // standing on a box or hanging from a bar: a fixed object is ground too
  return other.kind == physics::ContactSide::Kind::kObject && !spec.objects[other.index].dynamic;
}

KdController::KdController(const anim::BodyModel& model, const KdParams& params)
    : model_(&model),
      params_(params),
      parents_(BodyParents(model)),
      rule_(parents_),
      filter_(params.support.smoothing_time),
      hits_(parents_, params.hit_response) {
  const int n = model.num_bodies();
  for (const anim::Body& body : model.bodies) {
    CartesianServoParams servo;
    if (params.gains == ServoGains::kPerBodyMass) {
      servo = CartesianServoParamsForBody(body.mass, TransverseInertia(body), params.servo);
    } else {
      // one set of gains for every body, as the paper has it, strong enough to dominate
      // gravity and contact at y = 1; damping is held below what an explicit force can damp
      // in one step on a light body (d dt / m < 1/2, leaving room for the joint tracker's own
      // damping on the same motion), which keeps hands and feet stable at 1 kHz
      servo = params.uniform;
      const double dt = params.timestep;
      servo.d_p = std::min(servo.d_p, 0.5 * body.mass / dt);
      const double inertia = std::min(TransverseInertia(body), AxialInertia(body));
      servo.d_r = std::min(servo.d_r, 0.5 * inertia / dt);
      servo.k_r = std::min(servo.k_r, 0.25 * inertia / (dt * dt));
    }
    if (params.k_p) servo.k_p = *params.k_p;
    if (params.d_p) servo.d_p = *params.d_p;
    if (params.max_force) servo.max_force = *params.max_force;
    if (params.saturation_s) servo.s = *params.saturation_s;
    servo_.push_back(servo);
    inertia_.push_back(TransverseInertia(body));
    reach_.push_back(Reach(body));
    const double strength = body.strength * params.strength_scale;
    strength_.push_back(strength);
    tracker_.push_back(ScaledForStrength(params.tracker, strength));
  }
  y_.assign(n, 0.0);
  y_target_.assign(n, 0.0);
  supports_ = std::make_unique<bool[]>(n);
  impulses_.assign(n, 0.0);
}

void KdController::Apply(physics::World& world, int c, const physics::KinematicState& target,
                         std::span<const physics::Contact> contacts) {
  world.GetCharacterState(c, state_);
  Apply(world, c, state_, target, contacts);
}

void KdController::Apply(physics::World& world, int c, const physics::CharacterState& state,
                         const physics::KinematicState& target,
                         std::span<const physics::Contact> contacts) {
  const anim::BodyModel& model = *model_;
  const int n = model.num_bodies();
  world.GetJointState(c, joints_);
  const physics::JointState& joints = joints_;

  // supports: bodies touching the ground or a fixed object, or within support_margin of the
  // ground: a foot that bounces for a millisecond is still standing, and treating the whole
  // body as airborne for that millisecond would drop every y to zero
  std::fill(supports_.get(), supports_.get() + n, false);
  for (int b = 0; b < n; ++b) {
    const Transform& frame = state.bodies.bodies_w[b];
    supports_[b] = frame.translation.z() - reach_[b] < params_.support_margin &&
                   anim::LowestPoint(model.bodies[b], frame) < params_.support_margin;
  }
  std::fill(impulses_.begin(), impulses_.end(), 0.0);
  const double dt = world.spec().timestep;
  for (const physics::Contact& contact : contacts) {
    for (const auto& [self, other] : {std::pair{contact.a, contact.b}, {contact.b, contact.a}}) {
      if (self.kind != physics::ContactSide::Kind::kCharacter || self.index != c) continue;
      if (IsSupport(other, world.spec())) {
        supports_[self.body] = true;
      } else if (other.kind != physics::ContactSide::Kind::kGround) {
        impulses_[self.body] += contact.force_w.norm() * dt;  // a hit
      }
    }
  }
  // a body holding on to a grip is a support too: the bar carries the weight as the ground does
  // (Eq. 8's k then counts from the hand, so a hanging character's legs are the most dynamic)
  const auto& grips = world.spec().grips;
  for (std::size_t g = 0; g < grips.size(); ++g) {
    if (grips[g].character == c && world.grip_active(static_cast<int>(g))) {
      supports_[grips[g].body] = true;
    }
  }
  hits_.Update(impulses_, dt);
  const auto gain_scale = hits_.gain_scale();

  // KD weights: fixed, or Eq. 8 smoothed over time, then the per-body overrides
  if (params_.fixed_y) {
    std::fill(y_.begin(), y_.end(), std::clamp(*params_.fixed_y, 0.0, 1.0));
  } else {
    rule_.Weights(supports(), params_.support, {}, y_target_);
    const auto smoothed = filter_.Update(y_target_, dt);
    std::copy(smoothed.begin(), smoothed.end(), y_.begin());
  }
  if (!params_.y_overrides.empty()) {
    for (int b = 0; b < n; ++b) {
      if (!std::isnan(params_.y_overrides[b])) y_[b] = std::clamp(params_.y_overrides[b], 0.0, 1.0);
    }
  }
  for (int b = 0; b < n; ++b) y_[b] *= gain_scale[b];

  const bool stable_pd = params_.tracker_kind == TrackerKind::kStablePd;
  if (stable_pd) {
    world.GetJointDynamics(c, spd_.mass, spd_.bias);
    const Eigen::Index nv = spd_.bias.size();
    for (Eigen::VectorXd* v :
         {&spd_.error, &spd_.velocity, &spd_.target_velocity, &spd_.kp, &spd_.kd}) {
      v->setZero(nv);  // the free root keeps K = 0: no torque, coupling kept in M
    }
  }
  for (int b = 0; b < n; ++b) {
    const anim::Body& body = model.bodies[b];
    // servo at the centre of mass: the force then makes no torque about it
    const Transform& t_w = target.bodies_w[b];
    const Vec3 t_com_offset = t_w.rotation * body.com;
    BodyState wanted{
        t_w.translation + t_com_offset, t_w.rotation,
        target.linear_velocities_w[b] + target.angular_velocities_w[b].cross(t_com_offset),
        target.angular_velocities_w[b]};
    const Transform& s_w = state.bodies.bodies_w[b];
    const Vec3 s_com_offset = state.com_positions_w[b] - s_w.translation;
    BodyState current{state.com_positions_w[b], s_w.rotation,
                      state.bodies.linear_velocities_w[b] +
                          state.bodies.angular_velocities_w[b].cross(s_com_offset),
                      state.bodies.angular_velocities_w[b]};
    if (y_[b] > 0) {
      Wrench w = CartesianServo(servo_[b], wanted, current, y_[b]);
      if (params_.feedforward && !target.com_accelerations_w.empty()) {
        w.force_w += y_[b] * body.mass * (target.com_accelerations_w[b] - world.spec().gravity);
        w.torque_w += y_[b] * inertia_[b] * target.angular_accelerations_w[b];
      }
      world.ApplyBodyForce(c, b, w.force_w);
      world.ApplyBodyTorque(c, b, w.torque_w);
    }
    if (body.parent < 0) continue;

    // joint tracker (Eq. 7) on the joint to the parent, in the child frame
    const Transform& p_w = target.bodies_w[body.parent];
    const Quat target_relative = p_w.rotation.conjugate() * t_w.rotation;
    const Vec3 target_velocity =
        t_w.rotation.conjugate() *
        (target.angular_velocities_w[b] - target.angular_velocities_w[body.parent]);
    if (stable_pd) {
      // gather the joint-space problem; ApplyStablePd solves it for all joints at once
      const int i = world.JointDofIndex(c, b);
      const JointTrackerParams& g = tracker_[b];
      if (body.kind == anim::BodyJointKind::kHinge) {
        const Vec3& axis = body.hinge_axis;
        spd_.error[i] = HingeJointError(
            joints.hinge_angles[b],
            HingeAngle(body.rotation_in_parent.conjugate() * target_relative, axis));
        spd_.velocity[i] = joints.velocities[b].dot(axis);
        spd_.target_velocity[i] = target_velocity.dot(axis);
        spd_.kp[i] = gain_scale[b] * g.k_q;
        spd_.kd[i] = gain_scale[b] * g.d_q;
      } else {
        spd_.error.segment<3>(i) = BallJointError(joints.rotations[b], target_relative);
        spd_.velocity.segment<3>(i) = joints.velocities[b];
        spd_.target_velocity.segment<3>(i) = target_velocity;
        spd_.kp.segment<3>(i).setConstant(gain_scale[b] * g.k_q);
        spd_.kd.segment<3>(i).setConstant(gain_scale[b] * g.d_q);
      }
      continue;
    }
    if (body.kind == anim::BodyJointKind::kHinge) {
      const Vec3& axis = body.hinge_axis;
      const double tau =
          HingeJointTorque(tracker_[b], joints.hinge_angles[b], joints.velocities[b].dot(axis),
                           HingeAngle(body.rotation_in_parent.conjugate() * target_relative, axis),
                           target_velocity.dot(axis), strength_[b]);
      world.ApplyJointTorque(c, b, gain_scale[b] * tau * axis);
    } else {
      const Vec3 tau = BallJointTorque(tracker_[b], joints.rotations[b], joints.velocities[b],
                                       target_relative, target_velocity, strength_[b]);
      world.ApplyJointTorque(c, b, gain_scale[b] * tau);
    }
  }
  if (stable_pd) ApplyStablePd(world, c);
}

// Stable PD (Tan, Liu and Turk 2011) over all joints at once, then each joint clamped to its
// strength as the PD tracker is. The prediction leaves out the Cartesian servo and contacts
// (tau_ext = 0): they are not known in joint space before the step.
void KdController::ApplyStablePd(physics::World& world, int c) {
  const anim::BodyModel& model = *model_;
  auto tau = StablePdTorques(spd_.mass, spd_.bias, spd_.error, spd_.velocity, spd_.target_velocity,
                             Eigen::VectorXd(), spd_.kp, spd_.kd, {.dt = params_.timestep});
  if (!tau) return;  // a broken mass matrix: the divergence guard resets the character
  for (int b = 1; b < model.num_bodies(); ++b) {
    const anim::Body& body = model.bodies[b];
    const int i = world.JointDofIndex(c, b);
    if (body.kind == anim::BodyJointKind::kHinge) {
      const double t = std::clamp((*tau)[i], -strength_[b], strength_[b]);
      world.ApplyJointTorque(c, b, t * body.hinge_axis);
    } else {
      Vec3 t = tau->segment<3>(i);
      if (t.norm() > strength_[b]) t *= strength_[b] / t.norm();
      world.ApplyJointTorque(c, b, t);
    }
  }
}

}  // namespace tandem::control
