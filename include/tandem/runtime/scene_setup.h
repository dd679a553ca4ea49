// A scene file turned into what simulates it: characters loaded and placed, KD parameters,
// objects and launches, supervisors. Shared by `tandem run` and `tandem serve` (and, to come,
// batch runs and Python).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "tandem/control/simulation.h"
#include "tandem/controllers/registry.h"
#include "tandem/core/error.h"
#include "tandem/io/scene.h"
#include "tandem/recognition/example_clock.h"
#include "tandem/supervisor/supervisor.h"

namespace tandem::runtime {

// A supervised character's supervisor and the definitions of its pool, clips loaded.
struct SupervisorSetup {
  supervisor::SupervisorSpec spec;
  std::vector<controllers::ControllerConfig> controllers;
};

struct SceneSimulation {
  control::SimulationSpec spec;
  std::vector<double> file_scales;    // (ncharacters) [m per BVH unit] of each capture
  std::vector<Transform> placements;  // (ncharacters) capture frame -> world (floor, yaw, offset)
  // (ncharacters) per frame of each LS character's motion, what its policy did (empty for
  // characters without [character.ls]; a dynamic character's, composed in the simulation loop,
  // only for the first frames its start state is sampled from)
  std::vector<std::vector<control::LsFrame>> ls_frames;
  // (ncharacters) for LS characters with a recognizer (`recognizer` in [character.ls]): what
  // follows the performer to give q_exp's time (unset: the example's own clock). `tandem run`
  // has already used it on the motion; `tandem serve` follows each live performer with it.
  std::vector<std::optional<recognition::PhaseFollowerSpec>> ls_follow;
  // (ncharacters) per frame of an LS character's motion with a recognizer, whether the clock
  // followed the performance (ExampleClock::following); empty otherwise
  std::vector<std::vector<std::uint8_t>> ls_followed;
  // (ncharacters) an LS character's motion before the policy composed it (q_rt, placed in the
  // world; empty for characters without [character.ls]), and q_exp's time at each of its
  // frames (empty: the example's own clock): what `tandem run` composes a dynamic character's
  // frames from again as the simulation reaches them (control/ls_stream.h)
  std::vector<anim::Motion> ls_performers;
  std::vector<std::vector<double>> ls_example_times;
  // (ncharacters) the supervised characters' ([character.supervisor]), unset for the others
  std::vector<std::optional<SupervisorSetup>> supervisors;
};

Result<SceneSimulation> BuildSimulationSpec(const io::Scene& scene);

// The supervisors of `setups` (SceneSimulation::supervisors) created on `sim` and added to it as
// hooks; per character the supervisor, or null for characters without one.
Result<std::vector<supervisor::Supervisor*>> AddSupervisors(
    std::vector<std::optional<SupervisorSetup>>& setups, control::Simulation& sim);

}  // namespace tandem::runtime
