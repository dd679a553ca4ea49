// A scene file turned into what simulates it: characters loaded and placed, KD parameters,
// objects and launches. Shared by `tandem run` and `tandem serve`.
#pragma once

#include <vector>

#include "tandem/control/simulation.h"
#include "tandem/core/error.h"
#include "tandem/io/scene.h"

namespace tandem::apps {

struct SceneSimulation {
  control::SimulationSpec spec;
  std::vector<double> file_scales;    // (ncharacters) [m per BVH unit] of each capture
  std::vector<Transform> placements;  // (ncharacters) capture frame -> world (floor, yaw, offset)
  // (ncharacters) per frame of each LS character's motion, what its policy did (empty for
  // characters without [character.ls])
  std::vector<std::vector<control::LsFrame>> ls_frames;
};

Result<SceneSimulation> BuildSimulationSpec(const io::Scene& scene);

}  // namespace tandem::apps
