#include "tandem/control/kd_controller.h"

#include <algorithm>
#include <cmath>

#include "tandem/anim/ik.h"
#include "tandem/control/stable_pd.h"
#include "tandem/control/support_routing.h"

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

// A body whose contacts press with this share of the character's weight is held by them: its own
// servo drops (KdParams::through_supports); a lighter touch, proportionally less. One that presses
// with less than kSupportLoad of it bears none of the routed wrenches (a foot lifting off).
constexpr double kRoutingLoad = 0.2;
constexpr double kSupportLoad = 0.02;
constexpr double kLoadSmoothing = 0.02;  // [s] of the contacts' load (they flicker per step)
constexpr double kPlacementFade = 0.15;  // [s] a lifted foot's placement offset fades over
// [s] a flight longer than this ending [m] this far from the target (the bodies' mean distance)
// is a landing whose target eases over kLandingEase [s]
constexpr double kFlightBeforeLanding = 0.1;
constexpr double kLandingError = 0.1;
constexpr double kLandingEase = 0.5;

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
      hits_(parents_, params.hit_response),
      router_(model) {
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
  load_.assign(n, 0.0);
  load_smoothed_.assign(n, 0.0);
  wrenches_.assign(n, Wrench{});
  points_l_.resize(n);
  points_step_.resize(n);
  weight_ = 0;
  for (const anim::Body& body : model.bodies) weight_ += body.mass * 9.81;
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
  bool touching = false;  // a real support: a contact with the ground or a fixed object, a grip
  std::fill(load_.begin(), load_.end(), 0.0);
  ++step_;
  for (const physics::Contact& contact : contacts) {
    for (const auto& [self, other] : {std::pair{contact.a, contact.b}, {contact.b, contact.a}}) {
      if (self.kind != physics::ContactSide::Kind::kCharacter || self.index != c) continue;
      if (IsSupport(other, world.spec())) {
        supports_[self.body] = true;
        touching = true;
        load_[self.body] += std::abs(contact.force_w.dot(contact.normal_w));
        // where it touches, kept in the body's frame for the steps its contacts skip
        std::vector<Vec3>& points = points_l_[self.body];
        if (points_step_[self.body] != step_) points.clear();
        points_step_[self.body] = step_;
        if (points.size() < 8) {
          const Transform& frame = state.bodies.bodies_w[self.body];
          points.push_back(frame.rotation.conjugate() * (contact.position_w - frame.translation));
        }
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
      touching = true;
      load_[grips[g].body] = std::numeric_limits<double>::infinity();  // a grip holds on
    }
  }
  // a landing far from the target (touching again after a flight, the bodies a tenth of a metre
  // from theirs on average: a drop, not a run's footfall): the target eases from the pose it
  // lands in (KdParams::through_supports)
  if (touching && unsupported_time_ > kFlightBeforeLanding &&
      MeanError(state, target) > kLandingError) {
    landed_time_ = 0;
    landing_ = state.bodies.bodies_w;
  } else if (landed_time_ >= 0) {
    landed_time_ += dt;
  }
  unsupported_time_ = touching ? 0.0 : unsupported_time_ + dt;
  // the solver's contacts of a standing foot come and go from step to step (one to four corners
  // of its box, with the force moving between them): what a support carries is its load over
  // kLoadSmoothing, so the routed torques do not chatter with them
  const double keep = std::exp(-dt / kLoadSmoothing);
  for (int b = 0; b < n; ++b) {
    load_smoothed_[b] = std::isinf(load_[b]) ? load_[b]
                        : std::isinf(load_smoothed_[b])
                            ? load_[b]
                            : keep * load_smoothed_[b] + (1 - keep) * load_[b];
  }
  hits_.Update(impulses_, dt);
  const auto gain_scale = hits_.gain_scale();
  // through the supports, under the support rule (KdParams::through_supports)
  const bool routed = params_.through_supports && !params_.fixed_y;
  const physics::KinematicState& goal = routed ? PlaceFeet(EaseLanding(target), state, dt) : target;

  // KD weights: fixed, or Eq. 8 smoothed over time, then the per-body overrides; the airborne
  // rule's virtual support lets go of a character unsupported for too long
  const double allowance =
      params_.max_unsupported_time.value_or(std::numeric_limits<double>::infinity());
  released_ = !touching && unsupported_time_ > allowance;
  if (params_.fixed_y) {
    std::fill(y_.begin(), y_.end(), std::clamp(*params_.fixed_y, 0.0, 1.0));
  } else {
    SupportRuleParams rule = params_.support;
    if (released_) rule.airborne = AirborneRule::kPureDynamic;
    rule_.Weights(supports(), rule, {}, y_target_);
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
    const Transform& t_w = goal.bodies_w[b];
    const Vec3 t_com_offset = t_w.rotation * body.com;
    BodyState wanted{t_w.translation + t_com_offset, t_w.rotation,
                     goal.linear_velocities_w[b] + goal.angular_velocities_w[b].cross(t_com_offset),
                     goal.angular_velocities_w[b]};
    const Transform& s_w = state.bodies.bodies_w[b];
    const Vec3 s_com_offset = state.com_positions_w[b] - s_w.translation;
    BodyState current{state.com_positions_w[b], s_w.rotation,
                      state.bodies.linear_velocities_w[b] +
                          state.bodies.angular_velocities_w[b].cross(s_com_offset),
                      state.bodies.angular_velocities_w[b]};
    Wrench& w = wrenches_[b];
    w = Wrench{};
    // the feed-forward through the supports is the target's inverse dynamics done by the joints
    // (a muscle's, not an outside force): all of it wherever the character stands on something,
    // y of it in flight, where it is an outside force as Eq. 5's
    const double fy = routed && touching ? 1.0 : y_[b];
    if (y_[b] > 0) w = CartesianServo(servo_[b], wanted, current, y_[b]);
    // (a target without accelerations, a live performer's, still has its weight)
    if (fy > 0 && params_.feedforward) {
      const bool moving = !goal.com_accelerations_w.empty();
      w.force_w += fy * body.mass *
                   ((moving ? goal.com_accelerations_w[b] : Vec3::Zero()) - world.spec().gravity);
      if (moving) w.torque_w += fy * inertia_[b] * goal.angular_accelerations_w[b];
    }
    if (body.parent < 0) continue;

    // joint tracker (Eq. 7) on the joint to the parent, in the child frame
    const Transform& p_w = goal.bodies_w[body.parent];
    const Quat target_relative = p_w.rotation.conjugate() * t_w.rotation;
    const Vec3 target_velocity =
        t_w.rotation.conjugate() *
        (goal.angular_velocities_w[b] - goal.angular_velocities_w[body.parent]);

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
  ApplyServoWrenches(world, c, state);
}

// [m] the mean distance of the bodies' centres of mass from their targets'.
double KdController::MeanError(const physics::CharacterState& state,
                               const physics::KinematicState& target) const {
  double sum = 0;
  for (std::size_t b = 0; b < state.com_positions_w.size(); ++b) {
    sum += (state.com_positions_w[b] - target.bodies_w[b].Apply(model_->bodies[b].com)).norm();
  }
  return sum / static_cast<double>(std::max<std::size_t>(1, state.com_positions_w.size()));
}

// Landed after a flight: the target eases from the pose the body came down in to its own over
// kLandingEase (positions and rotations blended, velocities and accelerations scaled with the
// blend), as legs that take a drop bend and rise; springing at once to a target that may be far
// above (a let-go's, a jump's) would throw the body back up off its feet.
const physics::KinematicState& KdController::EaseLanding(const physics::KinematicState& target) {
  if (!(landed_time_ >= 0 && landed_time_ < kLandingEase)) return target;
  const double x = landed_time_ / kLandingEase, w = x * x * (3 - 2 * x);
  eased_ = target;
  for (std::size_t b = 0; b < eased_.bodies_w.size(); ++b) {
    Transform& t = eased_.bodies_w[b];
    t.translation = (1 - w) * landing_[b].translation + w * t.translation;
    t.rotation = landing_[b].rotation.slerp(w, t.rotation);
  }
  for (auto* v : {&eased_.linear_velocities_w, &eased_.angular_velocities_w,
                  &eased_.com_accelerations_w, &eased_.angular_accelerations_w}) {
    for (Vec3& q : *v) q *= w;
  }
  return eased_;
}

// Where a foot the ground holds is not where its target is (it came down early or late, a step
// short or long, and the target foot swings on while the ground stops the simulated one), the
// servos of its shank and thigh would pull the leg towards a pose the planted foot cannot take,
// and through the supports ask the ground for the impossible. While the foot is held and its
// target rests too, its target is where it stands (the horizontal offset taken each step) and
// the leg's targets follow by a two-bone solve from the target hip; once either lifts, the
// offset fades over kPlacementFade, so the swing returns to the capture's.
const physics::KinematicState& KdController::PlaceFeet(const physics::KinematicState& target,
                                                       const physics::CharacterState& state,
                                                       double dt) {
  const anim::BodyModel& model = *model_;
  adapted_ = target;
  for (int side = 0; side < 2; ++side) {
    const bool left = side == 0;
    const int foot = model.segment_to_body[static_cast<int>(left ? anim::Segment::kFootLeft
                                                                 : anim::Segment::kFootRight)];
    const int shank = model.bodies[foot].parent;
    const int thigh = model.bodies[shank].parent;
    Vec3& offset = placement_offset_[side];
    // held by the ground while its target rests too: once the target lifts the foot into its
    // swing, the leg follows the target again and takes the foot off the ground
    const bool held =
        load_smoothed_[foot] > 0.5 * kRoutingLoad * weight_ &&
        anim::LowestPoint(model.bodies[foot], target.bodies_w[foot]) < params_.support_margin;
    if (held) {
      offset = state.bodies.bodies_w[foot].translation - target.bodies_w[foot].translation;
      offset.z() = 0;
    } else {
      offset *= std::exp(-dt / kPlacementFade);
    }
    placed_[side] = held;
    if (offset.squaredNorm() < 1e-6) continue;
    Transform& t = adapted_.bodies_w[thigh];
    Transform& k = adapted_.bodies_w[shank];
    Transform& f = adapted_.bodies_w[foot];
    const anim::Body& knee = model.bodies[shank];
    const Vec3 axis = knee.kind == anim::BodyJointKind::kHinge
                          ? Vec3(k.rotation * knee.hinge_axis)
                          : Vec3((t.translation - k.translation)
                                     .cross(f.translation - k.translation)
                                     .normalized());
    if (!axis.allFinite()) continue;
    const anim::TwoBoneTurns turns = anim::SolveTwoBone(t.translation, k.translation, f.translation,
                                                        axis, f.translation + offset);
    const auto about = [](const Quat& q, const Vec3& pivot, const Transform& x) {
      return Transform{q * x.rotation, pivot + q * (x.translation - pivot)};
    };
    const Quat foot_rotation = f.rotation;
    k = about(turns.knee, k.translation, k);
    f = about(turns.knee, k.translation, f);
    k = about(turns.hip, t.translation, k);
    f = about(turns.hip, t.translation, f);
    t = about(turns.hip, t.translation, t);
    f.rotation = foot_rotation;
  }
  return adapted_;
}

// The servos' wrenches onto the character: through its supports (KdParams::through_supports,
// support_routing.h), or from outside each body as Eq. 5 has it; what is from outside is the
// residual.
void KdController::ApplyServoWrenches(physics::World& world, int c,
                                      const physics::CharacterState& state) {
  const int n = static_cast<int>(y_.size());
  supports_list_.clear();
  if (params_.through_supports && !params_.fixed_y) {
    for (int b = 0; b < n; ++b) {
      if (!(load_smoothed_[b] > kSupportLoad * weight_)) continue;
      Support s{.body = b, .load = load_smoothed_[b], .grip = std::isinf(load_smoothed_[b])};
      if (s.grip) {
        for (const physics::GripSpec& g : world.spec().grips) {
          if (g.character == c && g.body == b) {
            s.points_w.push_back(state.bodies.bodies_w[b].Apply(g.anchor_l));
            break;
          }
        }
      } else {
        // where its centre of pressure may go: a sole's whole bottom face (the corners of its box
        // below the foot's frame, on the floor), else where the body touches. A foot on its toe
        // still has its heel to come down on: the router's torque then turns it flat, where
        // the toe's contacts alone would keep it on its toe.
        const Transform& frame = state.bodies.bodies_w[b];
        const anim::Body& body = model_->bodies[b];
        if (body.box) {
          const Quat r = frame.rotation * body.box_rotation;
          const Vec3 centre = frame.Apply(body.box_center);
          for (int i = 0; i < 4; ++i) {
            const Vec3 corner(i & 1 ? 1 : -1, i & 2 ? 1 : -1, -1);
            s.points_w.push_back(centre + r * corner.cwiseProduct(body.box_half_extents));
          }
        } else {
          for (const Vec3& p : points_l_[b]) s.points_w.push_back(frame.Apply(p));
        }
        if (s.points_w.empty()) continue;
        // a body the ground holds needs no servo of its own
        const double held = std::min(1.0, s.load / (kRoutingLoad * weight_));
        wrenches_[b].force_w *= 1 - held;
        wrenches_[b].torque_w *= 1 - held;
      }
      supports_list_.push_back(std::move(s));
    }
  }
  residual_force_.setZero();
  residual_torque_.setZero();
  // nothing bears the character (in flight, or its feet off the floor for a moment): through the
  // supports it is held from outside only when the scene says so (airborne = hold, an unlimited
  // max_unsupported_time); else its servos keep its pose by its joints alone (the wrenches'
  // internal part) and its flight is ballistic
  const bool hold = !std::isfinite(params_.max_unsupported_time.value_or(0.0));
  if (supports_list_.empty() && params_.through_supports && !params_.fixed_y && !hold) {
    router_.Route(wrenches_, state, {}, world.spec().ground_friction, kRoutingLoad * weight_,
                  routed_);
    for (int b = 1; b < n; ++b) {
      const Vec3& t = routed_.joint_torques_w[b];
      if (!t.isZero()) {
        world.ApplyJointTorque(c, b, state.bodies.bodies_w[b].rotation.conjugate() * t);
      }
    }
    return;
  }
  if (supports_list_.empty()) {
    for (int b = 0; b < n; ++b) {
      const Wrench& w = wrenches_[b];
      if (w.force_w.isZero() && w.torque_w.isZero()) continue;
      world.ApplyBodyForce(c, b, w.force_w);
      world.ApplyBodyTorque(c, b, w.torque_w);
      residual_force_ += w.force_w;
      residual_torque_ += w.torque_w + (state.com_positions_w[b] - state.com).cross(w.force_w);
    }
    return;
  }
  router_.Route(wrenches_, state, supports_list_, world.spec().ground_friction,
                kRoutingLoad * weight_, routed_);
  for (int b = 1; b < n; ++b) {
    const Vec3& t = routed_.joint_torques_w[b];
    if (!t.isZero())
      world.ApplyJointTorque(c, b, state.bodies.bodies_w[b].rotation.conjugate() * t);
  }
  world.ApplyBodyForce(c, 0, routed_.residual_force_w);
  world.ApplyBodyTorque(c, 0, routed_.residual_torque_w);
  residual_force_ = routed_.residual_force_w;
  residual_torque_ = routed_.residual_torque_w +
                     (state.com_positions_w[0] - state.com).cross(routed_.residual_force_w);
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
