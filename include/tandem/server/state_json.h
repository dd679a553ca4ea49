// The JSON of the viewer protocol's `scene` and `state` messages (docs/protocol.md), for any
// world: the live server publishes them, `tandem run` stores them in replay.html.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/control/simulation.h"
#include "tandem/core/math.h"

namespace tandem::server {

struct LiveEvent {
  std::string kind;  // "launch", "divergence", "throw", "push", "performer", "reset", "set", ...
  double time = 0;   // [s] simulation time
  std::string who;   // character or object
  std::string detail;
  std::vector<control::EventField> fields;  // the simulation's payload (control/simulation.h)
};
// A simulation event as the viewers see it.
LiveEvent ToLiveEvent(const control::SimulationEvent& e);

// A character's LS policy at one instant (control/ls_policy.h, paper 1 section 3).
struct LsView {
  std::span<const double> x;  // (nbodies) LS weight of each body's joint: 1 the example, 0 q_rt
  double example_time = 0;    // [s] where q_exp is in the example
  std::string_view action;    // the example's action (empty when the scene names none)
  int following = -1;         // the recognizer follows the performer (1) or not (0); -1: none
};

// One character at one instant.
struct CharacterFrame {
  std::string_view name;
  const anim::BodyModel* body = nullptr;
  std::span<const Transform> bodies_w;  // (nbodies) simulated body frames, world
  std::span<const Transform> target_w;  // (nbodies) target body frames, world
  std::span<const double> y;            // (nbodies) or empty (then `default_y`)
  double default_y = 0;
  double error = 0;  // [m] mean tracking error
  bool live = false;
  std::int64_t performer_seq = -1;
  const LsView* ls = nullptr;  // the character's LS policy, if it has one
  // the supervisor's active controller (control::Simulation::controller_name); empty: none
  std::string_view controller;
  bool dynamic = true;  // under physics (false: kinematic playback)
};

// {"type":"scene",...}: the characters' bodies and the objects of `spec`.
std::string SceneJson(const control::SimulationSpec& spec);

// {"type":"state",...}
std::string StateJson(double time, double realtime_factor, bool paused, std::uint64_t seq,
                      std::span<const CharacterFrame> characters,
                      std::span<const Transform> objects_w, std::span<const LiveEvent> events);

}  // namespace tandem::server
