// An LS character's motion composed as the simulation runs, so that its constraint states S_c^vc
// include what the simulated body touches (paper 1, section 3: x compares "the constraint state
// of the end-effectors on the user against those on the virtual character"). Composing the whole
// motion before simulating (ApplyLsPolicy) cannot know the contacts: a character that lets go of
// a bar and lands would keep its landed feet "free", x = 1 on its legs, and follow the hanging
// example on the floor.
//
// The performer's frames go through the policy one by one, each with the character's contacts
// when the simulation comes within two frames of it (Simulation::touching_support: the ground, a
// fixed object; debounced), and are written into the character's motion
// (Simulation::SetMotionFrame), which the simulation then samples as it samples any motion:
// interpolated between frames, velocities from neighbours. The two frames of look-ahead are what
// that interpolation needs; with no contacts to change x, the frames are the ones ApplyLsPolicy
// composes, bit for bit.
//
// Usage:
//   auto stream = control::LsStream::Create(*sim, c, performer, example_times);
//   each step: stream->ComposeAhead(*sim, sim->time() + sim->spec().timestep); sim->Step();
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "tandem/anim/motion.h"
#include "tandem/control/ls_policy.h"
#include "tandem/control/simulation.h"
#include "tandem/core/error.h"

namespace tandem::control {

// Whether a character's LS motion is composed as the simulation runs (an LsStream): a dynamic
// character with an LS policy. A kinematic character's touches change nothing, so it plays the
// motion composed before simulating (ApplyLsPolicy).
inline bool ComposedInLoop(const CharacterSetup& setup) {
  return setup.ls && setup.controller != ControllerKind::kKinematic;
}

class LsStream {
 public:
  // Character `character` of `sim` with an LS policy (CharacterSetup::ls; its grips become
  // holds, CreateLsPolicy). `performer` is q_rt over time: the character's motion before
  // composition (placed in the world; as many frames as the simulation's motion of the
  // character, the same skeleton). `example_times` is empty (the example on its own clock: the
  // motion time of each frame) or (performer.num_frames) [s]: q_exp's time at each frame (a
  // recognizer's, LsPolicy::ApplyAtExampleTime). Fails, naming the character, on a mismatch.
  static Result<LsStream> Create(const Simulation& sim, int character, anim::Motion performer,
                                 std::vector<double> example_times = {});

  // Composes, with the character's contacts now, every frame the target at simulation time t [s]
  // is interpolated from (the frame at the motion time and the two after it) that is not yet
  // composed for the pass of the motion played then, and the frames before it in order. Call it
  // before each Step with t = the step's end time. A looping motion is composed anew on each
  // pass, the policy's state (contacts, x) carried over.
  void ComposeAhead(Simulation& sim, double t);

  // (nframes composed so far, at most the motion's) what the policy did at each frame of the
  // character's motion, the last time it was composed
  std::span<const LsFrame> frames() const { return frames_; }
  const LsPolicy& policy() const { return policy_; }
  int character() const { return character_; }

 private:
  LsStream(int character, LsPolicy policy, anim::Motion performer,
           std::vector<double> example_times)
      : character_(character),
        policy_(std::move(policy)),
        performer_(std::move(performer)),
        example_times_(std::move(example_times)) {}
  void Compose(Simulation& sim, int pass, int frame);

  int character_ = 0;
  LsPolicy policy_;
  anim::Motion performer_;
  std::vector<double> example_times_;
  std::vector<LsFrame> frames_;
  int next_pass_ = 0;   // the next frame to compose: frame next_frame_ of pass next_pass_
  int next_frame_ = 0;  // (a pass is one play of the motion; only a looping one has more)
  std::vector<std::uint8_t> touching_;  // (neffectors) scratch
};

}  // namespace tandem::control
