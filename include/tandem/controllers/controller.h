// A controller of the second paper (§2.1): a black box that a supervisor asks two things. Before
// it is active: can you take this character from its current state, and how well (a bid)? While
// it is active: are you operating nominally, have you succeeded, have you failed? Kinematic ones
// play a motion the world follows exactly; dynamic ones give the KD controller a target to follow
// under physics. Anything that answers these may join a character's pool.
//
// Usage (the supervisor's side, supervisor/supervisor.h):
//   if (auto bid = controller.CanActivate(view)) ...;   // pre-condition, lower score wins
//   controller.Activate(view, *bid);
//   each step: controller.Target(view, target);  controller.Status(view);
#pragma once

#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/control/kd_controller.h"
#include "tandem/controllers/balance.h"
#include "tandem/core/math.h"
#include "tandem/physics/world.h"

namespace tandem::controllers {

enum class ControlMode { kKinematic, kDynamic };

// §2.1's post-conditions.
enum class ControllerStatus { kNominal, kSucceeded, kFailed };

// A dynamic object of the world as a controller sees it.
struct ObjectView {
  int index = 0;                 // in the world's objects
  Vec3 position = Vec3::Zero();  // [m] its centre
  Vec3 velocity = Vec3::Zero();  // [m/s]
  double radius = 0;             // [m] of a sphere around it
};

// What a controller sees of its character: the state after the last step and the time of the
// step about to be taken.
struct CharacterView {
  double time = 0;  // [s] simulation time the next step ends at
  const anim::BodyModel* body = nullptr;
  const physics::CharacterState* state = nullptr;  // bodies, COM, momentum after the last step
  // Eq. 1's features of the state (controllers/pose_features.h); the joints' velocities are the
  // struck ones (World::GetStruckJointState) when a kinematic character was touched. Set where
  // the supervisor asks for bids (CanActivate) or about a touch (Absorbs), empty elsewhere.
  std::span<const double> features;
  double standing_height = 0;  // [m] the character's standing pelvis height
  bool fallen = false;         // control::CharacterMetrics::fallen
  double tracking_error = 0;   // [m] mean body error to the last step's target
  Balance balance;             // falling, at rest (controllers/balance.h)
  bool dynamic = false;        // under physics now (a kinematic character does not fall)
  bool touched = false;        // an active object touched it in the last step
  // What the character would follow without a supervisor at `time`: its scene motion, or the
  // live performer streaming into it (control::Simulation::BaseTarget). Set only for pools with
  // a controller that follows it (Controller::follows_motion), else null.
  const physics::KinematicState* motion_target = nullptr;
  // The world's moving objects after the last step (dynamic ones). Set only for pools with a
  // controller that interrupts (Controller::interrupts), else empty.
  std::span<const ObjectView> objects;
};

// A controller's offer to take the character: `score` is Eq. 1's similarity s_i of its entry
// frame (lower is better), or another controller's measure of fit on the same scale.
struct Bid {
  double score = std::numeric_limits<double>::infinity();
  int clip = 0;  // the clip and frame it enters at (clip controllers)
  int frame = 0;
};

// Where a controller took over from another: the clip and time it was playing and how it was
// placed, so a dynamic tracking controller follows through the motion its kinematic controller
// was playing (§2.6.1).
struct Handover {
  int clip = 0;
  double clip_time = 0;                         // [s] in the clip at the switch
  Transform placement = Transform::Identity();  // clip -> world
  double time = 0;                              // [s] simulation time of the switch
};

class Controller {
 public:
  virtual ~Controller() = default;

  virtual const std::string& name() const = 0;
  virtual ControlMode mode() const = 0;

  // Pre-condition: a bid if it can take the character from `view`'s state, else none.
  virtual std::optional<Bid> CanActivate(const CharacterView& view) const = 0;
  // Takes over with the bid it made, or following through from `from` (a kinematic
  // controller's playback handed to its tracking controller).
  virtual void Activate(const CharacterView& view, const Bid& bid) = 0;
  virtual void Activate(const CharacterView& view, const Handover& from) {
    (void)from;
    Activate(view, Bid{});
  }
  // The target of the step ending at view.time: body frames and velocities in the world.
  virtual void Target(const CharacterView& view, physics::KinematicState& out) = 0;
  // Post-condition while active.
  virtual ControllerStatus Status(const CharacterView& view) const = 0;
  // What this controller is playing now, for the one that follows through (see Handover).
  virtual std::optional<Handover> Playing(double time) const {
    (void)time;
    return std::nullopt;
  }
  // Dynamic controllers: the KD controller's settings while active.
  virtual const control::KdParams* kd() const { return nullptr; }
  // Kinematic controllers: whether a contact of `body` with the ground is part of the motion
  // (an implicit constraint of the clip: its foot is on its floor there), so the ground is
  // passive to the character there; `target` is this step's target.
  virtual bool GroundIsPassive(int body, const physics::KinematicState& target) const {
    (void)body;
    (void)target;
    return false;
  }
  // Kinematic controllers: whether a touch that left the character in `view`'s state (its struck
  // velocities) still matches the motion: then it stays kinematic, a secondary motion (§2.6).
  virtual bool Absorbs(const CharacterView& view) const {
    (void)view;
    return false;
  }
  // Whether it plays the character's own motion (CharacterView::motion_target).
  virtual bool follows_motion() const { return false; }
  // Whether it may take the character from a kinematic controller that is nominal: it is asked
  // for a bid at every arbitration, and sees the world's objects (CharacterView::objects).
  virtual bool interrupts() const { return false; }
  // Whether it runs over the follow-through of the controller it takes over from (a reflex over
  // the clip's tracking controller): the supervisor activates that follow-through as at a K→D
  // switch and hands it over with Layer (null: there is none).
  virtual bool layers() const { return false; }
  virtual void Layer(Controller* under) { (void)under; }
  // Names of objects and characters passive to the character while this controller is active.
  virtual std::span<const std::string> passive() const { return {}; }
};

// One controller of a supervisor's pool, and which dynamic controller follows through for it
// (a kinematic controller's tracking controller: its index in the pool, -1 for none).
struct PoolEntry {
  std::unique_ptr<Controller> controller;
  int follow_through = -1;
};

}  // namespace tandem::controllers
