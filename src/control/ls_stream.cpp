#include "tandem/control/ls_stream.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "tandem/core/assert.h"

namespace tandem::control {

Result<LsStream> LsStream::Create(const Simulation& sim, int c, anim::Motion performer,
                                  std::vector<double> example_times) {
  constexpr std::string_view kWhat = "cannot compose the LS motion in the simulation";
  if (c < 0 || c >= sim.num_characters()) {
    return Error{std::string(kWhat), "character", fmt::format("no character {}", c)};
  }
  const CharacterSetup& setup = sim.spec().characters[c];
  if (!setup.ls) return Error{std::string(kWhat), setup.name, "the character has no LS policy"};
  if (performer.num_frames != setup.motion.num_frames ||
      performer.num_joints() != setup.motion.num_joints() || !(performer.frame_rate > 0)) {
    return Error{std::string(kWhat), setup.name,
                 fmt::format("the performer's motion must be the character's {} frames of {} "
                             "joints, got {} frames of {}",
                             setup.motion.num_frames, setup.motion.num_joints(),
                             performer.num_frames, performer.num_joints())};
  }
  if (!example_times.empty() &&
      example_times.size() != static_cast<std::size_t>(performer.num_frames)) {
    return Error{std::string(kWhat), setup.name, "one example time per performer frame"};
  }
  auto policy = CreateLsPolicy(setup);
  if (!policy) return policy.error();
  return LsStream(c, std::move(*policy), std::move(performer), std::move(example_times));
}

void LsStream::ComposeAhead(Simulation& sim, double t) {
  const CharacterSetup& setup = sim.spec().characters[character_];
  const int n = performer_.num_frames;
  const double duration = setup.motion.duration();
  // where the target at t is sampled (Simulation::MotionTime: start + t, looped or held) and
  // on which pass: a looping motion has wrapped (start + t - m) / duration times
  const double m = sim.MotionTime(character_, t);
  const int pass = setup.loop && duration > 0
                       ? static_cast<int>(std::lround((setup.start + t - m) / duration))
                       : 0;
  // the frames KinematicTrack interpolates from there: the one at m and the next (its velocity a
  // central difference needs the one after that)
  const int frame = std::clamp(static_cast<int>(std::floor(m * performer_.frame_rate)), 0, n - 1);
  const int last = std::min(frame + 2, n - 1);
  while (next_pass_ < pass || (next_pass_ == pass && next_frame_ <= last)) {
    Compose(sim, next_pass_, next_frame_);
    if (++next_frame_ == n) {
      ++next_pass_;
      next_frame_ = 0;
    }
  }
}

void LsStream::Compose(Simulation& sim, int pass, int f) {
  const CharacterSetup& setup = sim.spec().characters[character_];
  const double rate = performer_.frame_rate;
  // the frame's motion time, counting the passes before (the example's own clock runs on, its
  // loop its own), and the scene time it is played at, which the grips' holds are on (frames
  // before `start` on the first pass are never played; they are composed at 0, as
  // ApplyLsPolicy's first frames are)
  const double motion_time = pass * setup.motion.duration() + f / rate;
  const double scene_time = std::max(0.0, motion_time - setup.start);
  // the first frame of a pass is played when the last pass's last frame is: no time between
  const double dt = f == 0 ? 0.0 : 1.0 / rate;
  TouchingEffectors(sim, character_, policy_.spec().effectors, touching_);
  const double example_time = example_times_.empty() ? motion_time : example_times_[f];
  const anim::Pose pose =
      policy_.ApplyAtExampleTime(performer_.frame(f), example_time, scene_time, dt, touching_);
  sim.SetMotionFrame(character_, f, pose);
  if (frames_.size() <= static_cast<std::size_t>(f)) frames_.resize(f + 1);
  frames_[f] = policy_.last();
}

}  // namespace tandem::control
