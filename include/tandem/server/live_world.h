// The world the live server simulates: a control::Simulation (so the same targets, control,
// measurements and events as `tandem run`), with each character's target coming either from its
// scene motion or from a performer's live pose stream (Simulation::SetExternalTarget; through the
// character's LS policy when it has one), and with
// the controller's parameters changeable while it runs (the /control commands).
// Single-threaded: the server's simulation thread owns it.
//
// Usage:
//   auto live = server::LiveWorld::Create(spec, placements);   // Result<LiveWorld>
//   live->SetLivePose(c, frame);        // a performer's frame, already decoded and checked
//   live->Step();                       // one physics step
//   std::string state = live->StateJson();
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "tandem/control/ls_stream.h"
#include "tandem/control/simulation.h"
#include "tandem/core/error.h"
#include "tandem/physics/world.h"
#include "tandem/recognition/example_clock.h"
#include "tandem/runtime/scene_setup.h"
#include "tandem/server/protocol.h"
#include "tandem/server/scene_performer.h"
#include "tandem/server/state_json.h"

namespace tandem::server {

// Dynamic spheres the server adds to every world for `throw` commands; they rest far away
// (100 m out) until thrown.
inline constexpr int kProjectiles = 4;

class LiveWorld {
 public:
  // `placements` is empty or (ncharacters): performer frame -> world, applied to streamed roots
  // (the scene's yaw and offset with the capture's floor lowered to z = 0; see docs/protocol.md).
  // `follow` is empty or (ncharacters): for an LS character, a recognizer that follows its
  // performer and gives q_exp's time (unset: the example's own clock, the simulation's time).
  // `scene_performers` is empty or (ncharacters): for a dynamic LS character, what drives it
  // until a live performer does (unset, or a kinematic character: its scene motion as given).
  // `supervisors` is empty or (ncharacters): a supervised character's supervisor
  // (runtime/scene_setup.h), created again at every reset; a "motion" controller of its pool
  // plays the live performer's stream (controllers/motion_controller.h).
  static Result<LiveWorld> Create(
      control::SimulationSpec spec, std::vector<Transform> placements = {},
      std::vector<std::optional<recognition::PhaseFollowerSpec>> follow = {},
      std::vector<std::optional<ScenePerformer>> scene_performers = {},
      std::vector<std::optional<runtime::SupervisorSetup>> supervisors = {});

  int num_characters() const { return sim_->num_characters(); }
  // The scene with the server's projectiles added to its objects.
  const control::SimulationSpec& spec() const { return sim_->spec(); }
  const physics::World& world() const { return sim_->world(); }
  const control::Simulation& simulation() const { return *sim_; }
  double time() const { return sim_->time(); }
  // Index of the named character, or -1.
  int FindCharacter(const std::string& name) const;
  int num_joints(int character) const;

  // A performer's frame becomes the character's target from the next step on (velocities from
  // the last frames at `rate` [Hz]).
  void SetLivePose(int character, const PoseFrame& frame, double rate);
  // The performer left: the character holds its last live pose (zero velocity) and settles.
  void ReleaseLive(int character);
  bool live(int character) const { return live_[character].active; }
  // A character with an LS policy (CharacterSetup::ls): each performer frame is q_rt, and the
  // target is the composed and repaired pose (control/ls_policy.h), the effectors the simulated
  // character touches a support with constrained for it (Simulation::touching_support). What the
  // last frame's policy did (before any live frame, that of the scene performer's frame played
  // now), or null for a character without one or before its first frame.
  const control::LsFrame* ls_frame(int character) const;
  // The recognizer following a character's performer (q_exp's time), or null for a character
  // without one.
  const recognition::PhaseFollower* follower(int character) const {
    return follow_[character] ? &*follow_[character] : nullptr;
  }
  // Seq of the last performer frame in the target, or -1.
  std::int64_t live_seq(int character) const { return live_[character].seq; }

  // An event for the viewers' log (a driver's steering, say), at the current time.
  void Note(std::string kind, std::string who, std::string detail) {
    events_.push_back({std::move(kind), time(), std::move(who), std::move(detail)});
  }

  // Applies a checked control command; fails (naming the field) on unknown characters or bodies.
  // Pause, step and reset are the caller's loop's business except that reset rebuilds the world.
  Status Apply(const Command& command);

  // One physics step: pushes, then Simulation::Step (targets, KD control, step, measurements).
  void Step();

  double tracking_error(int character) const {
    return sim_->metrics(character).tracking_error_mean;
  }
  // The static description viewers need once: bodies' shapes, objects.
  std::string SceneJson() const;
  // The state of this instant as one /view message; takes the events since the last call.
  std::string StateJson(double realtime_factor, bool paused, std::uint64_t publish_seq);

 private:
  LiveWorld() = default;
  Status Build(control::SimulationSpec spec);
  void UpdateTarget(int character);
  // The scene performer's frame played now while no live frame has arrived, else -1.
  int scene_frame(int character) const;
  int FindBody(int character, const std::string& name, Error& error) const;

  struct Live {
    bool active = false;
    std::int64_t seq = -1;
    anim::Motion frames;  // the last few frames, for velocities
    double time = 0;      // [s] the performer's own clock: 1 / rate per frame since it started
  };
  struct Push {
    int character = 0, body = 0;
    Vec3 force = Vec3::Zero();
    double until = 0;  // [s]
  };

  std::optional<control::Simulation> sim_;
  std::vector<Transform> placements_;
  std::vector<Live> live_;
  std::vector<std::optional<control::LsPolicy>> ls_;                  // (ncharacters)
  std::vector<std::optional<recognition::PhaseFollower>> follow_;     // (ncharacters)
  std::vector<std::optional<ScenePerformer>> scene_performers_;       // (ncharacters)
  std::vector<std::optional<runtime::SupervisorSetup>> supervisors_;  // (ncharacters)
  std::vector<supervisor::Supervisor*> supervised_;  // (ncharacters) null: not supervised
  // (ncharacters) composing a scene performer's frames into the simulation's motion; rebuilt
  // with the simulation, used while no live frame has arrived
  std::vector<std::optional<control::LsStream>> streams_;
  std::optional<physics::KinematicState> live_target_;  // scratch for UpdateTarget
  std::vector<std::uint8_t> touching_;  // scratch: an LS character's effectors touching
  std::vector<Push> pushes_;
  std::vector<LiveEvent> events_;
  int first_projectile_ = 0;
  int next_projectile_ = 0;
};

}  // namespace tandem::server
