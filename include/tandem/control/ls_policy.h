// An LS policy (paper 1, section 3): per frame, the live pose q_rt of a performer and the example
// pose q_exp become q^ = f(x) (ls_compositor.h), which pose repair then corrects to meet the
// example's stored constraints (a hand on a bar) and the body's joint ranges.
//
// One Apply per performer frame:
//   1. the performer's constraint states: each effector in floor contact (anim/contacts.h:
//      height above z = 0 and speed, with hysteresis), or as given;
//   2. the character's: an effector is constrained while one of the example's constraints on it
//      holds at the example's current time and, where the character grips with that effector
//      (LsPolicySpec::holds), a grip holds at the scene's current time; or while the simulated
//      character touches a support with it (the caller's `character_touching`: feet landed on
//      the floor are constrained for the character as they are for the performer);
//   3. x = LsWeights(...) (1 on the branches of S_c^u ∩ S_f^vc), smoothed by a halflife (by
//      touch_halflife where a touch moves it);
//   4. q^ = ComposeLsPose(q_rt, q_exp, x), the root's translation the example's or q_rt's (the
//      performer's, moved to where the character is, while the character touches a support
//      with an effector the performer has constrained: it stands where the performer stands);
//   5. repair: SolveIk to the active constraints' targets (a world point, or where the example's
//      own effector is) over each effector's limb, within the body model's joint ranges; what
//      the limbs cannot reach, the root's translation makes up.
//
// The example must already be on the character's skeleton and placed in the world
// (anim/retarget.h; apps/scene_setup.cpp does both for scene files).
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/anim/contacts.h"
#include "tandem/anim/ik.h"
#include "tandem/anim/motion.h"
#include "tandem/core/error.h"

namespace tandem::control {

// One of the example's stored constraints, on the example's own clock.
struct LsConstraint {
  anim::Segment effector = anim::Segment::kHandLeft;  // one of LsPolicySpec::effectors
  double start = 0;                                   // [s] example time, >= 0
  double end = 0;                                     // [s] >= start
  std::optional<Vec3> target_w;  // [m] world point; unset: the example's effector position
};

// A window of scene time over which the character holds on with an effector physically (a grip
// on a bar, control::GripSetup). The example's constraints are on the example's clock, which
// knows nothing of the grip: without this, a hand that has let go of the bar would still be
// repaired onto it (and, touching it, still be a support of the KD rule), so the body would not
// really let go.
struct LsHold {
  anim::Segment effector = anim::Segment::kHandLeft;
  double start = 0;                                      // [s] scene time it takes hold
  double end = std::numeric_limits<double>::infinity();  // [s] lets go (held over [start, end))

  bool HoldsAt(double t) const { return start <= t && t < end; }  // as GripSetup::HoldsAt
};

struct LsPolicySpec {
  anim::BodyModel body;     // the character's (its skeleton is the example's and q_rt's)
  anim::Skeleton skeleton;  // the character's
  anim::Pose reference;     // the pose `body` was built from: the zero of the joint ranges
  anim::Motion example;     // q_exp over time: starts at 0 s, placed in the world
  bool loop = true;         // the example repeats (else holds its last frame)
  std::vector<anim::Segment> effectors = {anim::Segment::kHead, anim::Segment::kHandLeft,
                                          anim::Segment::kHandRight, anim::Segment::kFootLeft,
                                          anim::Segment::kFootRight};
  std::vector<LsConstraint> constraints;
  // an effector with holds is free (its constraints do not hold) at a scene time outside all of
  // them; an effector with none is constrained as the example's constraints say
  std::vector<LsHold> holds;
  // per effector, constrained for the performer; unset: detected from floor contact
  std::optional<std::vector<std::uint8_t>> performer_constrained;
  anim::ContactThresholds contacts;
  double halflife = 0.15;  // [s] >= 0, of x's changes
  // [s] >= 0, of the changes of x (and of the root's weight, LsFrame::root_example) toward what
  // the simulated character's touches make it (Apply's `character_touching`): a body landing
  // on its feet needs its target down with it within a few frames (0: at once). Back from a
  // touch, x moves with `halflife`
  double touch_halflife = 0.02;
  // [s] >= 0: when q_exp's time jumps (the recognizer's clock locks on or relocks, a looped
  // example starts over), q_exp goes from the pose it was at to the new one with this halflife
  // instead of at once: the jump's offset decays while the new motion plays (0: at once)
  double jump_halflife = 0.1;
  bool root_from_example = true;  // q^'s root translation: the example's (else q_rt's)
  anim::IkOptions ik{.max_iterations = 60, .tolerance = 1e-4, .pull = 0.0, .max_pull_step = 0.02};
  // repair keeps each joint within its body's range of the reference pose (anim::TraitsOf), or
  // within as far as the example itself turns it there, if further (a hang lifts the arms
  // beyond the shoulder range the body model gives for standing)
  bool joint_limits = true;
  // what the limbs cannot reach within their ranges, the root's translation makes up (by the
  // targets' mean miss; a body hanging from a grip hangs where the grip is)
  bool root_follows_constraints = true;
};

// What the last Apply did.
struct LsFrame {
  double example_time = 0;              // [s] of q_exp
  std::vector<std::uint8_t> performer;  // (neffectors) constrained for the performer
  std::vector<std::uint8_t> character;  // (neffectors) constrained for the character
  std::vector<std::uint8_t> touching;   // (neffectors) of those, touching as the caller said
  std::vector<double> x;                // (njoints) smoothed weights used
  // [0, 1] the weight of q_exp's root translation in q^ (the rest q_rt's), smoothed as x: 1
  // with root_from_example, 0 while the character touches something with an effector the
  // performer has constrained (it stands where the performer stands), 0 without
  double root_example = 1;
  std::vector<anim::IkTarget> targets;          // active constraints' targets
  std::vector<anim::Segment> target_effectors;  // (ntargets) which effector each is
  double error_before = 0;                      // [m] largest target distance in q^
  double error_after = 0;                       // [m] after repair
  int iterations = 0;                           // IK iterations used
};

class LsPolicy {
 public:
  // Fails, naming what, when an effector or a constraint's effector is not on the body or a
  // constraint's effector is not one of `effectors`.
  static Result<LsPolicy> Create(LsPolicySpec spec);

  // The composed and repaired pose for a performer pose q_rt (of the character's skeleton, in
  // the world) at scene time t [s], which is also the example's clock, dt [s] after the
  // previous call. `character_touching` is empty (nothing touched) or (neffectors): nonzero
  // where the simulated character touches a support with the effector (the ground, a fixed
  // object such as a bar; control::TouchingEffectors, already debounced), which makes it
  // constrained for the character whatever the example's constraints say. It changes x and
  // q^'s root (LsFrame::root_example), not the repair's targets: those are still the example's
  // constraints'.
  anim::Pose Apply(const anim::Pose& q_rt, double t, double dt,
                   std::span<const std::uint8_t> character_touching = {});
  // The same with q_exp, and the example's constraints, at `example_time` [s] of the example
  // (0 at its first frame; looped or held past its end as `loop` says) chosen by the caller: the
  // recognized phase of the performance (recognition/example_clock.h, paper 1 section 3: q_exp
  // "advances with the performance") instead of the example's own clock. The holds are looked
  // up at `scene_time` [s]. dt and character_touching as in Apply.
  anim::Pose ApplyAtExampleTime(const anim::Pose& q_rt, double example_time, double scene_time,
                                double dt, std::span<const std::uint8_t> character_touching = {});
  // Forgets the contact states, x and the previous frame (a new performer).
  void Reset();

  const LsPolicySpec& spec() const { return spec_; }
  const LsFrame& last() const { return last_; }
  std::span<const int> effector_joints() const { return joints_; }

 private:
  explicit LsPolicy(LsPolicySpec spec) : spec_(std::move(spec)) {}
  double ExampleTime(double t) const;
  // q_exp at the frame's example time, blended out of a jump of that time (jump_halflife)
  anim::Pose ExamplePose(double example_time, double previous_time, double dt, bool first);
  std::size_t EffectorIndex(anim::Segment effector) const;     // in spec_.effectors
  bool Held(anim::Segment effector, double scene_time) const;  // LsPolicySpec::holds allow it

  LsPolicySpec spec_;
  std::vector<int> joints_;                 // (neffectors) skeleton joint of each effector
  std::vector<int> chains_;                 // (neffectors) IK chain length of each effector's limb
  std::vector<double> reaches_;             // (neffectors) [m] the limb's length along that chain
  std::vector<double> ranges_;              // (njoints) [rad] body model ranges, or empty
  std::vector<anim::IkJointLimit> limits_;  // (njoints) this frame's, or empty
  // state
  bool started_ = false;
  std::vector<std::uint8_t> contact_;  // (neffectors) detector state
  std::vector<Vec3> previous_w_;       // (neffectors) effector positions last frame
  std::vector<double> x_;              // (njoints)
  double root_example_ = 1;            // LsFrame::root_example
  Vec3 root_offset_ = Vec3::Zero();    // [m] over the floor, from q_rt's root to the literal root
  bool root_on_touch_ = false;         // root_example_ is going to 0 for a touch
  LsFrame last_;
  // q_exp after a jump of its time: the pose shown last frame, and the decaying offsets from
  // the example's pose to it (identity / zero when not blending)
  anim::Pose shown_exp_;
  std::vector<Quat> jump_rotations_;     // (njoints) shown = offset * example, local
  std::vector<Vec3> jump_translations_;  // (njoints) [m] shown = example + offset
  bool blending_ = false;
  // scratch
  std::vector<std::size_t> active_;  // indices of the constraints holding at this frame
  std::vector<std::uint8_t> held_;   // (neffectors) constrained by the example's constraints
  std::vector<Transform> world_;
  anim::Pose start_;
};

// A whole motion through a policy: frame f of `performer` at f / frame_rate. `frames` receives
// each frame's LsFrame when not null. `example_times` is empty (the example on its own clock:
// f / frame_rate) or (performer.num_frames) [s]: the example time of each frame.
// `scene_times` is empty (frame f at scene time f / frame_rate) or (performer.num_frames) [s]:
// the scene time each frame is played at, which the holds are looked up at.
anim::Motion ApplyLsPolicy(LsPolicy& policy, const anim::Motion& performer,
                           std::vector<LsFrame>* frames = nullptr,
                           std::span<const double> example_times = {},
                           std::span<const double> scene_times = {});

}  // namespace tandem::control
