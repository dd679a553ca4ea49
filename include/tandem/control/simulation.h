// A simulation: a physics world whose characters follow motions under their controllers, with the
// measurements `tandem run` reports (tracking error, falls, contacts, energy, y) and an event log.
// One tick: sample each character's target, control, step, measure.
//
// Usage:
//   auto sim = control::Simulation::Create(spec);   // Result<Simulation>
//   while (sim->time() < duration) sim->Step();
//   sim->metrics(0).tracking_error_mean;
#pragma once

#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/anim/floor.h"
#include "tandem/anim/motion.h"
#include "tandem/control/kd_controller.h"
#include "tandem/control/ls_policy.h"
#include "tandem/core/error.h"
#include "tandem/physics/world.h"

namespace tandem::control {

enum class ControllerKind { kKd, kKinematic, kRagdoll };

// A body of the character holding on to a world point (physics::GripSpec) over a time window.
struct GripSetup {
  int body = 0;                  // body index (a hand)
  Vec3 anchor_l = Vec3::Zero();  // [m] the point that holds on, in the body's frame
  Vec3 target_w = Vec3::Zero();  // [m] where, in the world
  double start = 0;              // [s] takes hold (simulation time)
  double end = std::numeric_limits<double>::infinity();  // [s] lets go

  bool HoldsAt(double t) const { return start <= t && t < end; }  // over [start, end)
};

// What PlaceMotion and PrepareCharacter did to a capture, for `tandem info` and `tandem run` to
// report.
struct CapturePreparation {
  int leading_frames = 0;   // pasted-on pose frames dropped (anim::LeadingPoseFrames)
  double leading_time = 0;  // [s] of the capture they took
  anim::Floor floor;        // the floor the capture was recorded on (anim::FitFloor)
  anim::Planting planting;  // its resting feet put on that floor (anim::PlantFeet)
  Transform placement;      // capture coordinates -> world: floor levelled, turned, offset
};

struct CharacterSetup {
  std::string name;
  anim::Motion motion;             // the target, placed in the world (see PlaceMotion)
  CapturePreparation preparation;  // how `motion` came from the capture
  anim::BodyModel body;
  double start = 0;  // [s] motion time at simulation time 0
  // past the end: loop (true: each cycle carries on from where the last ended, as root motion
  // does; the seam blended, anim/loop.h) or hold the last pose, standing still
  bool loop = false;
  ControllerKind controller = ControllerKind::kKd;
  KdParams kd;
  double joint_damping = 1.0;  // [N m s/rad] passive damping in the model
  // an LS policy: `motion` is then the composed and repaired motion; of a dynamic character,
  // `tandem run` and `tandem serve` compose the frames as the simulation reaches them, with its
  // contacts (control/ls_stream.h), and a live server runs the policy on each performer frame
  // (server/live_world.h)
  std::optional<LsPolicySpec> ls;
  std::vector<GripSetup> grips;  // a dynamic character hanging from a bar (kd or ragdoll)
};

// A launch aimed at a character's body, resolved when it is due.
struct AimedLaunch {
  int object = -1;  // object index
  double time = 0;  // [s]
  int character = -1;
  anim::Segment segment = anim::Segment::kThorax;
  // [m] start relative to the body's centre of mass in the character's frame when the launch is
  // due: x forward (where the hips face), y to its left, z up
  Vec3 from = Vec3(2, 0, 0);
  double speed = 6;  // [m/s]
};

struct SimulationSpec {
  double timestep = 0.001;
  Vec3 gravity = Vec3(0, 0, -9.81);
  double ground_friction = 1.0;
  std::vector<CharacterSetup> characters;
  std::vector<physics::ObjectSpec> objects;  // absolute launches inside
  std::vector<AimedLaunch> aimed_launches;
};

// The measurements of one character at the current step.
// [m] a foot whose lowest point is within this of the floor stands on it: in the target (the
// capture's contact, CharacterMetrics::target_foot_contact) as the KD rule counts a support
// (KdParams::support_margin)
inline constexpr double kFootContactHeight = 0.02;
inline constexpr double kFootTouchHold = 0.02;  // [s]

struct CharacterMetrics {
  double tracking_error_mean = 0;    // [m] mean over bodies of |com - target com|
  double tracking_error_max = 0;     // [m] max over bodies
  double root_height = 0;            // [m] pelvis origin above the ground
  double target_root_height = 0;     // [m]
  int contacts = 0;                  // contacts the character is part of
  double kinetic_energy = 0;         // [J]
  double target_kinetic_energy = 0;  // [J] what the target's motion carries (World::KineticEnergy)
  std::vector<double> y;             // (nbodies) KD weights (1 kinematic, 0 ragdoll)
  std::vector<double> body_errors;   // (nbodies) [m] |com - target com| per body
  // the character is down while its target is not: its pelvis below half its standing height,
  // or its trunk or head on the ground, with the target's pelvis and trunk up
  bool fallen = false;
  bool has_fallen = false;  // fallen at any step so far
  // the feet, left and right: the simulated foot's lowest point above the ground [m] and whether
  // it is on the ground (within kFootContactHeight, as the target's: the capture's foot on its
  // floor), and whether it touches the ground or a fixed object in the solver (within the last
  // kFootTouchHold: a resting foot's contacts come and go from step to step)
  std::array<double, 2> foot_height{}, target_foot_height{};
  std::array<bool, 2> foot_contact{}, target_foot_contact{}, foot_touch{};
  // what held the character that is neither its joints nor its contacts, in the last step: the
  // KD servos and feed-forward (KdController::residual_force) and its grips; force [N] (world),
  // torque [N m] about the centre of mass
  Vec3 residual_force = Vec3::Zero();
  Vec3 residual_torque = Vec3::Zero();
  Vec3 grip_force = Vec3::Zero();  // [N] the grips' part of residual_force
  // touches the ground or a fixed object, or a grip holds: what carries it honestly
  bool supported = false;
  double unsupported_time = 0;  // [s] since it last was supported (0 while it is)
  // (ngrips of the character) [m] each grip's distance from its target while it holds, else NaN
  std::vector<double> grip_errors;
  // (ngrips of the character) [m] each grip's anchor (the wrist) from its target, holding or not:
  // how far a hand that let go has come away from the bar
  std::vector<double> grip_distances;
};

// Sums over a run of one character, from the first step on (Simulation::totals).
struct CharacterTotals {
  long steps = 0;
  double time = 0;                 // [s] simulated
  double residual_impulse = 0;     // [N s] integral of |residual_force| over time
  double residual_force_max = 0;   // [N] largest |residual_force| of a step
  double grip_impulse = 0;         // [N s] integral of |grip_force|: the part the grips carried
  double unsupported_time = 0;     // [s] steps with no support, summed
  double longest_unsupported = 0;  // [s] the longest stretch of them
  double released_time = 0;        // [s] left to physics for being unsupported too long
  // per foot (left, right): steps the target's foot stood on its floor; of those, steps the
  // simulated foot was on the ground (CharacterMetrics::foot_contact), touched it, was within
  // 1 cm of it, and its lowest point's sum and largest [m]
  std::array<long, 2> target_stance_steps{}, stance_contact_steps{}, stance_touch_steps{},
      stance_close_steps{};
  std::array<double, 2> stance_height_sum{}, stance_height_max{};
  // the motion ended before the run did (held since, without a loop): the scene time [s], else
  // negative
  double motion_end_time = -1;
};

// What happened; its name in events.jsonl and the viewers' messages is EventKindName's.
enum class EventKind {
  kContactBegin,      // "contact_begin": a body touches something anew (body, other)
  kFall,              // "fall": down while its target is up (pelvis_height_m, target_height_m)
  kDivergence,        // "divergence": the physics blew up for the character
  kLaunch,            // "launch": a scripted or aimed launch of an object (speed_m_s)
  kMotionEnd,         // "motion_end": the motion ended, its last pose is held (duration_s)
  kUnsupported,       // "unsupported": the airborne rule let go of it (unsupported_s)
  kControllerSwitch,  // "controller_switch": a supervisor's (from, to, transition, reason)
  kControllerFailed,  // "controller_failed": a controller threw or gave NaN (controller, why)
  kControllerCycle,   // "controller_cycle": a D→D switch straight back refused (from, to)
};
std::string_view EventKindName(EventKind kind);

// One named value of an event's payload, for programs: a number (SI units, the key says which)
// or a text.
struct EventField {
  std::string key;
  std::variant<double, std::string> value;
};

struct SimulationEvent {
  EventKind kind = EventKind::kContactBegin;
  double time = 0;                 // [s]
  std::string character;           // or the object for launches
  std::string detail;              // the same for people, one line
  std::vector<EventField> fields;  // the payload, per kind as listed above
};

class Simulation;

// Work done in every step beside the characters' controllers: a supervisor switching its
// character between kinematic and dynamic control (supervisor/supervisor.h). BeforeStep runs
// first in Simulation::Step, before the step's targets are sampled (it may set controller
// targets, switch characters, change KD parameters); AfterStep last, once the step is taken, its
// states read and measured (the step's contacts are the world's).
class StepHook {
 public:
  virtual ~StepHook() = default;
  virtual void BeforeStep(Simulation& sim) = 0;
  virtual void AfterStep(Simulation& sim) = 0;
};

class Simulation {
 public:
  static Result<Simulation> Create(SimulationSpec spec);

  double time() const { return world_.time(); }
  const physics::World& world() const { return world_; }
  physics::World& world() { return world_; }
  const SimulationSpec& spec() const { return spec_; }
  int num_characters() const { return static_cast<int>(spec_.characters.size()); }

  void Step();

  // Hooks run in every step, in the order added (StepHook). The simulation owns them.
  StepHook& AddHook(std::unique_ptr<StepHook> hook);

  // Hands a KD character (ControllerKind::kKd) to physics or back to kinematic playback from the
  // next step on. Its state is kept: a kinematic character moves with its target's velocities,
  // so it keeps its momentum, and into physics it takes the velocities the last step's contacts
  // gave it (World::KeepStruckVelocities). Its KD controller starts over (weights from the rule).
  void SetDynamic(int character, bool dynamic);
  bool dynamic(int character) const { return !world_.kinematic(character); }

  // Whether a character is down only while its target is up (the default: a capture that lies
  // down is not a fall), or whenever it is down (false: its target is no motion to compare with,
  // as under a supervisor's protective controller, whose target is the falling body's own pose).
  void SetFallsByTarget(int character, bool by_target) { falls_by_target_[character] = by_target; }

  // What controls a character, for viewers and outputs: a supervisor's active controller (empty
  // for a character without one).
  void SetControllerName(int character, std::string name) {
    controller_names_[character] = std::move(name);
  }
  const std::string& controller_name(int character) const { return controller_names_[character]; }

  // An event of a hook, logged with the simulation's own (TakeEvents).
  void AddEvent(SimulationEvent event) { events_.push_back(std::move(event)); }

  // A target from outside the scene (a live performer's pose stream): from the next step on,
  // character c follows `target` (placed in the world, with velocities) instead of its motion,
  // until ClearExternalTarget. Its size must match the character's bodies.
  void SetExternalTarget(int character, const physics::KinematicState& target);
  void ClearExternalTarget(int character);
  bool has_external_target(int character) const { return external_[character].has_value(); }

  // What character c follows in the step being taken (ending at time() + timestep) when no
  // controller target replaces it: its external target if it has one, else its motion there.
  // Sampled once per step, when first asked for (a hook's BeforeStep may ask).
  const physics::KinematicState& BaseTarget(int character);
  // A supervisor's target: from the next step on, character c follows `target` instead of its
  // base target (which stays what a live performer or the motion gives), until
  // ClearControllerTarget. Its size must match the character's bodies.
  void SetControllerTarget(int character, const physics::KinematicState& target);
  void ClearControllerTarget(int character) { controlled_[character].reset(); }

  // New KD parameters for a character under the KD controller (its weights start over from the
  // rule); kinematic and ragdoll characters ignore them. The timestep is the simulation's.
  void SetKdParams(int character, KdParams params);
  const KdParams* kd_params(int character) const;

  // Launches dynamic object `object` now at body `body` of `character`, from `from` [m] in the
  // character's frame (x forward, y left, z up; see AimedLaunch) at `speed` [m/s] (> 0): a
  // ballistic throw that leads the body's current motion.
  void Throw(int object, int character, int body, const Vec3& from, double speed);

  // Replaces frame `frame` of the character's motion (CharacterSetup::motion, the same skeleton):
  // a motion composed as the simulation runs (control/ls_stream.h). The target is interpolated
  // between the frames around the motion time, with velocities from their neighbours, so a frame
  // should be written before the motion time comes within two frames of it; one written later
  // changes the target under the controller at once.
  void SetMotionFrame(int character, int frame, const anim::Pose& pose);

  // Whether body `body` of `character` touches a support: the ground or a fixed object (a bar,
  // a box to stand on; what the KD rule counts as one), at the last step or less than 0.1 s
  // before. The solver's contacts of a resting foot come and go every few milliseconds; within
  // the same gap a touch is one contact_begin event. A thrown ball or another character is not
  // a support.
  bool touching_support(int character, int body) const;

  const CharacterMetrics& metrics(int character) const { return metrics_[character]; }
  const CharacterTotals& totals(int character) const { return totals_[character]; }
  // The state read after the last step and the target it was driven toward.
  const physics::CharacterState& state(int character) const { return states_[character]; }
  const physics::KinematicState& target(int character) const { return targets_[character]; }
  // The simulated pose on the character's original skeleton (merged joints from the target).
  anim::Pose SimulatedPose(int character) const;
  anim::Pose TargetPose(int character) const;
  std::vector<SimulationEvent> TakeEvents();
  // [s] the time in the character's motion its target is sampled at, at simulation time t:
  // start + t, looped or held at the ends
  double MotionTime(int character, double t) const;
  // The loop cycle being played at simulation time t (0 without a loop), and where it puts the
  // motion: the loop displacement (anim/loop.h) applied that many times.
  int MotionCycle(int character, double t) const;
  Transform CycleDisplacement(int character, double t) const;

 private:
  Simulation(SimulationSpec spec, physics::World world);
  void Measure(int character, std::span<const physics::Contact> contacts);

  SimulationSpec spec_;
  physics::World world_;
  std::vector<std::optional<KdController>> controllers_;
  std::vector<physics::KinematicTrack> tracks_;
  std::vector<physics::KinematicState> targets_;
  std::vector<std::optional<physics::KinematicState>> external_;    // live targets, per character
  std::vector<std::optional<physics::KinematicState>> controlled_;  // SetControllerTarget
  std::vector<physics::KinematicState> base_targets_;  // (ncharacters) BaseTarget's, sampled at
  std::vector<double> base_times_;                     // this time [s] (NaN: not yet)
  std::vector<physics::CharacterState> states_;        // read once after each step
  std::vector<std::vector<bool>> touching_;            // per-step buffers of Measure
  std::vector<std::vector<physics::ContactSide>> touched_;
  std::vector<CharacterMetrics> metrics_;
  std::vector<CharacterTotals> totals_;
  std::vector<Transform> loop_displacements_;  // (ncharacters) one cycle's, identity unlooped
  // (ncharacters) the KD characters' standing pelvis height [m] (the body model's legs), for
  // telling a fall
  std::vector<double> standing_heights_;
  // [s] per character and body, the last time it touched anything (-inf: never): a contact
  // begins when a body touches after 0.1 s without touching, so the solver's on-off
  // flicker of a resting contact is one event
  std::vector<std::vector<double>> last_touch_;
  std::vector<std::vector<double>> last_support_;  // the same, of touching a support
  std::vector<bool> fallen_;
  std::vector<bool> falls_by_target_;          // (ncharacters) SetFallsByTarget
  std::vector<std::string> controller_names_;  // (ncharacters) SetControllerName
  std::vector<bool> aimed_done_;
  std::vector<int> first_grip_;  // (ncharacters) the world's index of each character's first grip
  std::vector<SimulationEvent> events_;
  std::vector<std::unique_ptr<StepHook>> hooks_;
};

// Per effector (a segment; one without a body is never touching), whether character c of `sim`
// touches a support with that effector's body (Simulation::touching_support): what the LS policy
// takes as the character's contacts (LsPolicy::Apply's `character_touching`). `out` is resized to
// (neffectors), 1 = touching.
void TouchingEffectors(const Simulation& sim, int character,
                       std::span<const anim::Segment> effectors, std::vector<std::uint8_t>& out);

// The character's LS policy (setup.ls, which must be set), its grips added as holds
// (LsPolicySpec::holds, on scene time): while no grip of a body holds, the LS constraints on that
// body's segment do not hold either, so the hand that lets go of the bar is free. The offline
// composition (apps/scene_setup.cpp) and the live one (server/live_world.h) both create the
// policy here, so a scene lets go alike in `tandem run` and `tandem serve`.
Result<LsPolicy> CreateLsPolicy(const CharacterSetup& setup);

// The motion moved into the world: its floor (anim::FitFloor) levelled onto z = 0, its resting
// feet put on it (anim::PlantFeet), then turned by `yaw` [rad] about Z and shifted by `offset`
// [m]. What was done goes to `report` when given (its leading_* fields untouched).
anim::Motion PlaceMotion(const anim::Motion& motion, const anim::BodyModel& body, double yaw,
                         const Vec3& offset, CapturePreparation* report = nullptr);

// A capture made ready to simulate: leading pasted-on poses dropped (LeadingPoseFrames), the body
// model built from it (hinges fitted to the clip, soles from its stance), the motion placed on
// the floor and in the world (PlaceMotion). The controller and its parameters are left at their
// defaults for the caller to set.
Result<CharacterSetup> PrepareCharacter(std::string name, const anim::Motion& capture,
                                        const anim::BodyModelOptions& options = {}, double yaw = 0,
                                        const Vec3& offset = Vec3::Zero());

}  // namespace tandem::control
