#include "tandem/control/ls_policy.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "tandem/anim/kinematics.h"
#include "tandem/anim/sampling.h"
#include "tandem/control/ls_compositor.h"
#include "tandem/core/assert.h"

namespace tandem::control {
namespace {

constexpr std::string_view kWhat = "cannot set up the LS policy";

// The limb an effector's repair may turn: a hand's up to the shoulder, a foot's up to the hip,
// the head's neck.
anim::Segment LimbRoot(anim::Segment effector) {
  using anim::Segment;
  switch (effector) {
    case Segment::kHandLeft:
      return Segment::kUpperArmLeft;
    case Segment::kHandRight:
      return Segment::kUpperArmRight;
    case Segment::kFootLeft:
      return Segment::kThighLeft;
    case Segment::kFootRight:
      return Segment::kThighRight;
    default:
      return Segment::kHead;
  }
}

}  // namespace

Result<LsPolicy> LsPolicy::Create(LsPolicySpec spec) {
  const int n = spec.skeleton.num_joints();
  if (spec.example.num_frames < 1 || spec.example.num_joints() != n) {
    return Error{std::string(kWhat), "example",
                 fmt::format("the example must be a non-empty motion of the character's skeleton "
                             "({} joints), got {} joints, {} frames",
                             n, spec.example.num_joints(), spec.example.num_frames)};
  }
  if (spec.reference.num_joints() != n) {
    return Error{std::string(kWhat), "reference", "not a pose of the character's skeleton"};
  }
  if (spec.effectors.empty()) return Error{std::string(kWhat), "effectors", "none given"};
  if (spec.performer_constrained && spec.performer_constrained->size() != spec.effectors.size()) {
    return Error{std::string(kWhat), "performer_constrained", "one state per effector"};
  }
  if (!spec.ik.Validate() || !spec.contacts.Validate() || !(spec.halflife >= 0) ||
      !(spec.jump_halflife >= 0) || !(spec.touch_halflife >= 0)) {
    return Error{std::string(kWhat), "options", "invalid IK, contact or halflife settings"};
  }
  for (const LsConstraint& c : spec.constraints) {
    if (std::find(spec.effectors.begin(), spec.effectors.end(), c.effector) ==
        spec.effectors.end()) {
      return Error{std::string(kWhat), "constraint",
                   fmt::format("the constraint's effector {} is not one of the policy's effectors",
                               anim::SegmentName(c.effector))};
    }
    if (!(c.end >= c.start)) {
      return Error{std::string(kWhat), "constraint", "end before start"};
    }
  }
  for (const LsHold& h : spec.holds) {
    if (!(h.end >= h.start)) return Error{std::string(kWhat), "hold", "end before start"};
  }
  LsPolicy p(std::move(spec));
  const anim::Skeleton& sk = p.spec_.skeleton;
  const anim::BodyModel& body = p.spec_.body;
  for (anim::Segment e : p.spec_.effectors) {
    const int b = body.segment_to_body[static_cast<int>(e)];
    const int joint = body.bodies[b].joint;
    p.joints_.push_back(joint);
    // chain: the joints from the effector's parent up to the limb root's joint (not a clavicle:
    // merged into the thorax body, the simulated body could not follow its turn)
    const int root = body.body(LimbRoot(e)).joint;
    int length = 0;
    int a = sk.parents[joint];
    for (; a >= 0; a = sk.parents[a]) {
      ++length;
      if (a == root) break;
    }
    p.chains_.push_back(std::max(length, 1));
    // the limb's reach: its bones from the chain's top joint down to the effector
    double reach = 0;
    for (int j = joint, k = 0; k < p.chains_.back() && j >= 0; ++k, j = sk.parents[j]) {
      reach += p.spec_.reference.translations[j].norm();
    }
    p.reaches_.push_back(reach);
  }
  if (p.spec_.joint_limits) {
    // each joint within its body's range of the reference pose (merged joints: the same range)
    p.limits_.resize(n);
    p.ranges_.assign(n, kPi);
    for (int j = 0; j < n; ++j) {
      p.limits_[j].reference_l = p.spec_.reference.rotations[j];
      const int b = body.joint_to_body[j];
      if (b <= 0 && j == body.bodies[0].joint) continue;  // the pelvis: free
      if (b < 0) continue;
      const anim::Body& bd = body.bodies[b];
      const double range =
          bd.kind == anim::BodyJointKind::kHinge ? std::max(bd.range, -bd.hinge_min) : bd.range;
      if (range > 0) p.ranges_[j] = std::min(range, kPi);
      if (bd.kind == anim::BodyJointKind::kHinge && bd.joint == j) {
        p.limits_[j].hinge = true;
        p.limits_[j].hinge_axis = bd.hinge_axis;
        p.limits_[j].hinge_min = bd.hinge_min;
        p.limits_[j].hinge_max = bd.range;
      }
    }
  }
  p.Reset();
  return p;
}

void LsPolicy::Reset() {
  const std::size_t ne = spec_.effectors.size();
  started_ = false;
  contact_.assign(ne, 0);
  previous_w_.assign(ne, Vec3::Zero());
  x_.assign(spec_.skeleton.num_joints(), 0.0);
  root_example_ = 1;
  root_offset_ = Vec3::Zero();
  root_on_touch_ = false;
  last_ = LsFrame{};
  blending_ = false;
}

anim::Pose LsPolicy::ExamplePose(double example_time, double previous_time, double dt, bool first) {
  anim::Pose q_exp = anim::SampleMotion(spec_.example, example_time);
  const int n = q_exp.num_joints();
  // a jump: the time went back, or further forward than the fastest tempo the phase clock
  // follows (3x) takes it, with a frame of slack
  const double advance = example_time - previous_time;
  const double slack = 1.0 / std::max(1.0, spec_.example.frame_rate);
  const bool jump = !first && (advance < -slack || advance > 3 * dt + slack);
  if (jump && spec_.jump_halflife > 0) {
    jump_rotations_.resize(n);
    jump_translations_.resize(n);
    for (int j = 0; j < n; ++j) {
      jump_rotations_[j] = (shown_exp_.rotations[j] * q_exp.rotations[j].conjugate()).normalized();
      jump_translations_[j] = shown_exp_.translations[j] - q_exp.translations[j];
    }
    blending_ = true;
  } else if (blending_) {
    const double keep = std::exp2(-dt / spec_.jump_halflife);
    double largest = 0;
    for (int j = 0; j < n; ++j) {
      jump_rotations_[j] = Quat::Identity().slerp(keep, jump_rotations_[j]);
      jump_translations_[j] *= keep;
      largest = std::max({largest, Quat::Identity().angularDistance(jump_rotations_[j]),
                          jump_translations_[j].norm()});
    }
    blending_ = largest > 1e-4;  // [rad], [m]: nothing left to see
  }
  if (blending_) {
    for (int j = 0; j < n; ++j) {
      q_exp.rotations[j] = (jump_rotations_[j] * q_exp.rotations[j]).normalized();
      q_exp.translations[j] += jump_translations_[j];
    }
  }
  shown_exp_ = q_exp;
  return q_exp;
}

std::size_t LsPolicy::EffectorIndex(anim::Segment effector) const {
  return static_cast<std::size_t>(
      std::find(spec_.effectors.begin(), spec_.effectors.end(), effector) -
      spec_.effectors.begin());
}

bool LsPolicy::Held(anim::Segment effector, double scene_time) const {
  bool gripping = false, held = false;
  for (const LsHold& h : spec_.holds) {
    if (h.effector != effector) continue;
    gripping = true;
    held = held || h.HoldsAt(scene_time);
  }
  return !gripping || held;
}

double LsPolicy::ExampleTime(double t) const {
  const double d = spec_.example.duration();
  if (d <= 0) return 0;
  if (spec_.loop) {
    const double m = std::fmod(t, d);
    return m < 0 ? m + d : m;
  }
  return std::clamp(t, 0.0, d);
}

anim::Pose LsPolicy::Apply(const anim::Pose& q_rt, double t, double dt,
                           std::span<const std::uint8_t> character_touching) {
  // the example's own clock: its time is the scene's
  return ApplyAtExampleTime(q_rt, t, t, dt, character_touching);
}

anim::Pose LsPolicy::ApplyAtExampleTime(const anim::Pose& q_rt, double example_time,
                                        double scene_time, double dt,
                                        std::span<const std::uint8_t> character_touching) {
  const anim::Skeleton& sk = spec_.skeleton;
  const anim::BodyModel& body = spec_.body;
  TANDEM_ASSERT(q_rt.num_joints() == sk.num_joints(), "q_rt is a pose of the character");
  const std::size_t ne = spec_.effectors.size();
  TANDEM_ASSERT(character_touching.empty() || character_touching.size() == ne,
                "one touching state per effector");
  LsFrame& f = last_;
  const bool first = !started_;
  const double previous_time = f.example_time;
  f.example_time = ExampleTime(example_time);

  // 1. the performer's constraint states: floor contact with hysteresis
  world_.resize(sk.num_joints());
  anim::ForwardKinematics(sk, q_rt.translations, q_rt.rotations, world_);
  f.performer.resize(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    const Transform& frame = world_[joints_[e]];
    const double height = anim::LowestPoint(
        body.bodies[body.segment_to_body[static_cast<int>(spec_.effectors[e])]], frame);
    const double speed = started_ && dt > 0 ? (frame.translation - previous_w_[e]).norm() / dt
                                            : 0.0;  // the first frame: as if still
    contact_[e] = anim::UpdateContact(spec_.contacts, contact_[e] != 0, height, speed);
    previous_w_[e] = frame.translation;
    f.performer[e] = spec_.performer_constrained ? (*spec_.performer_constrained)[e] : contact_[e];
  }

  // 2. the character's: the example's constraints that hold now (steps 4 and 5 use them too).
  // A constraint is on the example's clock, a grip on the scene's: an effector that has let go
  // of its grip (or not yet taken hold) is free whatever the example says, so x and the repair
  // treat it as any free effector, and its target no longer keeps it touching the bar (where
  // the KD support rule would count it as a support)
  active_.clear();
  for (std::size_t i = 0; i < spec_.constraints.size(); ++i) {
    const LsConstraint& c = spec_.constraints[i];
    if (f.example_time >= c.start && f.example_time <= c.end && Held(c.effector, scene_time)) {
      active_.push_back(i);
    }
  }
  f.character.assign(ne, 0);
  for (std::size_t i : active_) f.character[EffectorIndex(spec_.constraints[i].effector)] = 1;
  // and what the simulated character touches (paper 1, section 3: x compares "the constraint
  // state of the end-effectors on the user against those on the virtual character"): a foot
  // that has landed is constrained for the character, so where the performer stands too, x
  // goes to 0 and the leg follows the performer instead of an example that no longer holds
  // (a hang after letting go). It gives no repair target: where it touches, it already is
  held_ = f.character;
  f.touching.assign(ne, 0);
  bool touches = false;
  for (std::size_t e = 0; e < character_touching.size(); ++e) {
    f.touching[e] = character_touching[e] != 0;
    f.character[e] = f.character[e] || f.touching[e];
    touches = touches || (f.touching[e] && !held_[e]);
  }

  // 3. x, smoothed (the first frame starts at its target: nothing to pop from), and the weight
  // of the example's root translation: 1 (root_from_example), but 0 while the character touches
  // a support with an effector the performer has constrained too. The character then stands on
  // what the performer stands on, and its legs, literal there (x = 0), put its root where the
  // performer's legs put the performer's: the example's root (a body hanging at a bar) on top
  // of the performer's standing legs would hold the landed feet in the air.
  const std::vector<double> target = LsWeights(sk, joints_, f.performer, f.character);
  double root_target = spec_.root_from_example ? 1.0 : 0.0;
  for (std::size_t e = 0; e < ne; ++e) {
    if (f.touching[e] && f.performer[e]) root_target = 0.0;
  }
  const bool lands = spec_.root_from_example && root_target == 0.0 && !root_on_touch_;
  root_on_touch_ = spec_.root_from_example && root_target == 0.0;
  const double previous_root_example = root_example_;
  if (!started_) {
    x_ = target;
    root_example_ = root_target;
  } else if (!touches) {
    SmoothLsWeights(x_, target, dt, spec_.halflife);
    SmoothLsWeights(std::span(&root_example_, 1), std::span(&root_target, 1), dt, spec_.halflife);
  } else {
    // where a touch moves the target (it differs from the example's constraints' alone), x
    // moves there with touch_halflife: the simulated body that lands on the weights of an
    // example in the air is caught only by a target that comes down with it. Measured on
    // examples/hang_letgo.toml: with the 0.15 s halflife the feet's servos (y up to 0.9 at the
    // touch) pull them back toward the hanging legs' target, the body bounces and falls over
    const std::vector<double> untouched = LsWeights(sk, joints_, f.performer, held_);
    for (std::size_t j = 0; j < x_.size(); ++j) {
      const double halflife = target[j] != untouched[j] ? spec_.touch_halflife : spec_.halflife;
      SmoothLsWeights(std::span(&x_[j], 1), std::span(&target[j], 1), dt, halflife);
    }
    const double halflife = root_on_touch_ ? spec_.touch_halflife : spec_.halflife;
    SmoothLsWeights(std::span(&root_example_, 1), std::span(&root_target, 1), dt, halflife);
  }
  started_ = true;
  f.x = x_;
  f.root_example = root_example_;

  // 4. q^ = f(x)
  const anim::Pose q_exp = ExamplePose(f.example_time, previous_time, dt, first);
  anim::Pose q_hat = ComposeLsPose(q_rt, q_exp, x_);
  // the performer's root where a touch makes it literal, moved over the floor to where the
  // composed root was when the touch began: the character lands where it falls, not where the
  // performer is (a walker some way off), and moves on from there as the performer moves
  if (lands) {
    const Vec3 before = previous_root_example * q_exp.translations[0] +
                        (1 - previous_root_example) * (q_rt.translations[0] + root_offset_);
    root_offset_ = before - q_rt.translations[0];
    root_offset_.z() = 0;
  }
  if (root_example_ == 1.0) {
    q_hat.translations[0] = q_exp.translations[0];
  } else if (spec_.root_from_example) {
    q_hat.translations[0] = root_example_ * q_exp.translations[0] +
                            (1 - root_example_) * (q_rt.translations[0] + root_offset_);
  }
  // between the pelvis and a constrained effector, the joints merged into a body (a clavicle in
  // the thorax, extra spine segments) keep the body model's rotation: the simulated body is
  // rigid there, so a shoulder moved by the performer's clavicle or spine would put the
  // simulated hand off the bar by as much as it moved
  for (std::size_t i : active_) {
    const int effector_joint = joints_[EffectorIndex(spec_.constraints[i].effector)];
    for (int a = sk.parents[effector_joint]; a >= 0; a = sk.parents[a]) {
      const int b = body.joint_to_body[a];
      if (b >= 0 && body.bodies[b].joint != a) q_hat.rotations[a] = spec_.reference.rotations[a];
    }
  }

  // 5. repair toward the active constraints' targets
  f.targets.clear();
  f.target_effectors.clear();
  std::vector<Transform> example_w;
  for (std::size_t i : active_) {
    const LsConstraint& c = spec_.constraints[i];
    const std::size_t e = EffectorIndex(c.effector);
    Vec3 goal;
    if (c.target_w) {
      goal = *c.target_w;
    } else {
      if (example_w.empty()) example_w = anim::ForwardKinematics(sk, q_exp);
      goal = example_w[joints_[e]].translation;
    }
    f.targets.push_back({joints_[e], goal, chains_[e]});
    f.target_effectors.push_back(c.effector);
  }
  anim::IkOptions ik = spec_.ik;
  for (std::size_t j = 0; j < limits_.size(); ++j) {
    limits_[j].max_angle = std::max(
        ranges_[j], QuatAngularDistance(q_exp.rotations[j], limits_[j].reference_l) + 1e-6);
  }
  ik.limits = limits_;
  // a target beyond a limb's reach from where q^ puts the limb's root: the body moves toward
  // it first (to 98 % of the reach, the arm of a hanging body nearly straight), so the solver
  // does not spend its iterations stretching for what it cannot reach
  const Vec3 composed_root = q_hat.translations[0];
  if (spec_.root_follows_constraints && !f.targets.empty()) {
    anim::ForwardKinematics(sk, q_hat.translations, q_hat.rotations, world_);
    Vec3 move = Vec3::Zero();
    for (std::size_t t = 0; t < f.targets.size(); ++t) {
      const std::size_t e = EffectorIndex(f.target_effectors[t]);
      int top = joints_[e];
      for (int k = 0; k < chains_[e]; ++k) top = sk.parents[top];
      const Vec3 to = f.targets[t].position_w - world_[top].translation;
      const double reach = 0.98 * reaches_[e];
      if (to.norm() > reach) move += to * (1.0 - reach / to.norm());
    }
    q_hat.translations[0] += move / static_cast<double>(f.targets.size());
  }
  // start from the example's limbs where it holds a constraint: the example meets it (or nearly)
  // and is a real pose of that limb, so the local solver need not find its way from q^'s
  start_ = q_hat;
  for (const anim::IkTarget& target : f.targets) {
    for (int a = sk.parents[target.joint], k = 0; k < target.chain_length && a >= 0;
         ++k, a = sk.parents[a]) {
      start_.rotations[a] = q_exp.rotations[a];
    }
  }
  anim::IkResult repaired = anim::SolveIk(sk, q_hat, f.targets, ik, &start_);
  f.iterations = repaired.iterations;
  // what the limbs cannot reach (the performer's shoulders are elsewhere than the example's)
  // the whole body makes up by moving: a body hanging from a grip hangs where the grip is. The
  // root moves by the targets' mean miss, then the limbs meet what is left.
  if (spec_.root_follows_constraints && !f.targets.empty() &&
      repaired.max_error > spec_.ik.tolerance) {
    anim::ForwardKinematics(sk, repaired.pose.translations, repaired.pose.rotations, world_);
    Vec3 miss = Vec3::Zero();
    for (const anim::IkTarget& target : f.targets) {
      miss += target.position_w - world_[target.joint].translation;
    }
    repaired.pose.translations[0] += miss / static_cast<double>(f.targets.size());
    if (f.targets.size() > 1) {
      const anim::Pose from = repaired.pose;
      anim::Pose shifted_hat = q_hat;
      shifted_hat.translations[0] = repaired.pose.translations[0];
      repaired = anim::SolveIk(sk, shifted_hat, f.targets, ik, &from);
      f.iterations += repaired.iterations;
    } else {  // one target: the move meets it (up to rounding)
      anim::ForwardKinematics(sk, repaired.pose.translations, repaired.pose.rotations, world_);
      repaired.max_error =
          (world_[f.targets[0].joint].translation - f.targets[0].position_w).norm();
    }
  }
  f.error_after = repaired.max_error;
  f.error_before = 0;  // of q^ as composed, before any repair
  q_hat.translations[0] = composed_root;
  if (!f.targets.empty()) {
    anim::ForwardKinematics(sk, q_hat.translations, q_hat.rotations, world_);
    for (const anim::IkTarget& target : f.targets) {
      f.error_before =
          std::max(f.error_before, (world_[target.joint].translation - target.position_w).norm());
    }
  }
  return std::move(repaired.pose);
}

anim::Motion ApplyLsPolicy(LsPolicy& policy, const anim::Motion& performer,
                           std::vector<LsFrame>* frames, std::span<const double> example_times,
                           std::span<const double> scene_times) {
  TANDEM_ASSERT(example_times.empty() ||
                    example_times.size() == static_cast<std::size_t>(performer.num_frames),
                "one example time per performer frame");
  TANDEM_ASSERT(
      scene_times.empty() || scene_times.size() == static_cast<std::size_t>(performer.num_frames),
      "one scene time per performer frame");
  anim::Motion out;
  out.skeleton = performer.skeleton;
  out.frame_rate = performer.frame_rate;
  policy.Reset();
  if (frames) frames->clear();
  for (int i = 0; i < performer.num_frames; ++i) {
    const double dt = i > 0 ? 1.0 / performer.frame_rate : 0.0;
    const double t = i / performer.frame_rate;
    out.AppendFrame(policy.ApplyAtExampleTime(performer.frame(i),
                                              example_times.empty() ? t : example_times[i],
                                              scene_times.empty() ? t : scene_times[i], dt));
    if (frames) frames->push_back(policy.last());
  }
  return out;
}

}  // namespace tandem::control
