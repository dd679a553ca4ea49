// The supervisor of one character (second paper, §2.1 and §2.4-2.8): it owns a pool of
// controllers (controllers/controller.h), keeps one active, and switches when the world or the
// active controller says so:
//   K→D  at the step after an active object or character first touches the kinematic
//        character (unless its clip absorbs the touch, a secondary motion), to the clip's
//        tracking controller, which follows through from where the clip was; the state is kept,
//        so the character keeps its momentum;
//   D→K  when the dynamic controller has succeeded or failed and a kinematic controller bids by
//        Eq. 1; the character's state blends into the clip over blend_time;
//   K→K  when a clip has ended and another bids; blended over kk_blend_time;
//   D→D  when a dynamic controller has succeeded or failed and another's pre-condition holds.
// A controller that interrupts (a reflex) may take a kinematic character from a nominal one, over
// its follow-through (Controller::layers).
// Arbitration (asking the active controller's status and the others' bids) runs at `rate`;
// touches are checked every physics step. Every switch is an event "controller_switch". A
// controller that throws or gives a target that is not finite is failed by the supervisor (event
// "controller_failed"), never asked again, and another takes over; with none, the character is
// left to physics where it is.
//
// Usage:
//   auto sup = Supervisor::Create(spec, std::move(pool), sim);   // Result<unique_ptr<...>>
//   Supervisor& s = static_cast<Supervisor&>(sim.AddHook(std::move(*sup)));
//   while (...) sim.Step();           // the supervisor runs inside every step
//   s.active().name();
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "tandem/control/simulation.h"
#include "tandem/controllers/controller.h"
#include "tandem/core/error.h"
#include "tandem/supervisor/blend.h"

namespace tandem::supervisor {

struct SupervisorSpec {
  int character = 0;
  double rate = 60;         // [Hz] arbitration, > 0
  double blend_time = 0.5;  // [s] D→K (§2.5), > 0
  BlendCurve blend = BlendCurve::kSpline;
  double kk_blend_time = 0.5;  // [s] K→K (§2.7: 15 frames at 30 fps), > 0
  std::string start;           // the controller active at time 0 (kinematic); empty: the first
  std::vector<std::string> passive;  // objects and characters always passive to the character
};

using controllers::PoolEntry;

enum class Transition {
  kKinematicToDynamic,
  kDynamicToKinematic,
  kKinematicToKinematic,
  kDynamicToDynamic
};
// "K->D", "D->K", "K->K", "D->D"
const char* TransitionName(Transition t);

struct ControllerSwitch {
  double time = 0;         // [s] the first step under the new controller ends at this + timestep
  int from = -1, to = -1;  // pool indices
  Transition transition = Transition::kKinematicToDynamic;
  std::string reason;
  // [kg m/s], [kg m^2/s] the character's momentum when it switched (K→D: the same state goes on)
  Vec3 linear_momentum = Vec3::Zero(), angular_momentum = Vec3::Zero();
};

class Supervisor final : public control::StepHook {
 public:
  // Fails for an empty pool, a start that is not a kinematic controller of it, a follow-through
  // that is not a dynamic controller, a character that is not a KD character of `sim`, or bad
  // rates and blend times. Puts the character under its start controller (kinematic) at once.
  static Result<std::unique_ptr<Supervisor>> Create(SupervisorSpec spec,
                                                    std::vector<PoolEntry> pool,
                                                    control::Simulation& sim);

  // A user's request (§2.8: "the user specifies a new task"): the pool's controller `to` takes
  // over at the next step, following through from the active one where it can (a tracking
  // controller from its clip), else with its own bid or its first frame. Event reason `reason`.
  void Request(int to, std::string reason = "requested");

  // A disturbance no contact shows (a user's push on the live server): a kinematic character
  // goes dynamic at the next step, to its controller's follow-through, as at an active touch.
  void Disturb(std::string reason);

  void BeforeStep(control::Simulation& sim) override;
  void AfterStep(control::Simulation& sim) override;

  const controllers::Controller& active() const { return *pool_[active_].controller; }
  int active_index() const { return active_; }
  int pool_size() const { return static_cast<int>(pool_.size()); }
  const controllers::Controller& controller(int i) const { return *pool_[i].controller; }
  const std::vector<ControllerSwitch>& switches() const { return switches_; }
  const SupervisorSpec& spec() const { return spec_; }
  // Whether the D→K or K→K blend runs now.
  bool blending(double time) const { return blend_.active(time - blend_start_); }

 private:
  Supervisor(SupervisorSpec spec, std::vector<PoolEntry> pool);
  // The view of the character's state after the last step, without features (they cost, and
  // only bids and touches need them: UpdateFeatures).
  void UpdateView(const control::Simulation& sim, double time);
  void UpdateFeatures();
  // Asks the active controller's status (or takes it as failed) and, if it is done, switches to
  // the best bid; whether it switched.
  bool Arbitrate(control::Simulation& sim, bool failed);
  // While a kinematic controller is nominal: the interrupting controllers' bids (a reflex); the
  // best takes over. Whether one did.
  bool Interrupt(control::Simulation& sim);
  // The pool index of the lowest bid (into `best_bid`) among the controllers `eligible(i)` lets
  // bid, but for the active and broken ones; -1 for none. One that throws is broken from then on.
  template <typename Eligible>
  int BestBid(Eligible eligible, controllers::Bid& best_bid);
  // The active controller's target into target_; false (why in failure_) if it threw or is not
  // finite.
  bool ActiveTarget();
  void Switch(control::Simulation& sim, int to, Transition transition, std::string reason,
              const controllers::Bid* bid);
  // Whether what is on the other side of a contact is active to the character under the active
  // controller, and its name.
  bool ActiveTouch(const control::Simulation& sim, const physics::ContactSide& other,
                   int body) const;
  std::string NameOf(const control::Simulation& sim, const physics::ContactSide& other) const;

  SupervisorSpec spec_;
  std::vector<PoolEntry> pool_;
  int active_ = 0;
  double next_arbitration_ = 0;
  int pending_ = -1;  // a K→D decided after a step (or a request), taken before the next
  bool pending_request_ = false;
  std::string pending_reason_;
  PoseBlend blend_;
  double blend_start_ = 0;
  double standing_height_ = 0;  // [m] the character's (anim::StandingPelvisHeight)
  double last_touch_ = -1e9;    // [s] the last step an active object touched the character
  std::vector<ControllerSwitch> switches_;
  bool follows_motion_ = false;  // a controller of the pool plays the character's own motion
  bool interrupts_ = false;      // a controller of the pool may interrupt (a reflex)
  double cycle_noted_ = -1e9;    // [s] the last "controller_cycle" event
  std::vector<controllers::ObjectView> objects_;
  std::vector<bool> broken_;  // (pool) failed by the supervisor: threw or gave a non-finite target
  std::string failure_;
  // per-step buffers
  controllers::CharacterView view_;
  std::vector<double> features_;
  physics::JointState joints_;
  physics::KinematicState target_;
};

}  // namespace tandem::supervisor
