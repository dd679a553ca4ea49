// What drives a dynamic LS character in the live world while no live performer does.
#pragma once

#include <cstdint>
#include <vector>

#include "tandem/anim/motion.h"

namespace tandem::server {

// What drives a dynamic LS character while no live performer does: the scene's performer, q_rt
// over time (the character's motion before composition, as scene setup places it), and q_exp's
// time at each of its frames from a recognizer that followed it (empty: the example's own clock).
// The world composes it as the simulation reaches each frame (control::LsStream), with what the
// simulated body touches then, as `tandem run` does.
struct ScenePerformer {
  anim::Motion motion;
  std::vector<double> example_times;    // empty or (motion.num_frames) [s]
  std::vector<std::uint8_t> following;  // empty or (motion.num_frames): the clock followed it
};

}  // namespace tandem::server
