// The literal/symbolic (LS) compositor (paper 1, section 3): q^ = f(x), a per-joint blend of the
// live pose q_rt (x = 0, literal) and the example pose q_exp (x = 1, symbolic).
//
// The LS rule: x_i = 1 for joints on the branch of an end effector that is constrained for the
// performer and free for the character (S_c^u ∩ S_f^vc), 0 on the branches of the others. A
// joint below an effector (fingers, toes) takes its effector's value; a joint above several
// effectors, where branches meet (spine, pelvis), takes the mean of the effectors below it, the
// paper's "interpolated value". A performer standing on the floor driving a character that hangs
// from a bar: feet constrained for the performer, free for the character, so the legs follow the
// example (x = 1), the arms and head the performer (x = 0), the pelvis 2/5 of the way.
//
// f blends rotations by slerp (shortest arc) and non-root translations linearly. The root's
// translation is handled explicitly: by default it stays the performer's (the character is where
// the performer puts it); LsComposeOptions::blend_root_translation lerps it with the root's x
// instead, for an example already placed in the performer's frame.
//
// Changes of x are smoothed in time (SmoothLsWeights) so a contact change does not pop the pose.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "tandem/anim/motion.h"
#include "tandem/anim/skeleton.h"

namespace tandem::control {

// x per joint (njoints, in [0, 1]) from the effectors' constraint states. effector_joints are
// skeleton joints (each effector's own joint, e.g. the wrist); the two state arrays are
// (neffectors), nonzero = constrained. Joints with no effector above or below them get 0.
std::vector<double> LsWeights(const anim::Skeleton& skeleton, std::span<const int> effector_joints,
                              std::span<const std::uint8_t> performer_constrained,
                              std::span<const std::uint8_t> character_constrained);

// Moves x toward target with a first-order filter of the given halflife [s] (>= 0; 0 jumps):
// x += (1 - 2^(-dt / halflife)) (target - x). Both spans are (njoints); dt [s] >= 0.
void SmoothLsWeights(std::span<double> x, std::span<const double> target, double dt,
                     double halflife);

struct LsComposeOptions {
  bool blend_root_translation = false;  // false: the root stays where q_rt puts it
};

// q^ = f(x): q_rt and q_exp are poses of the same skeleton, x is (njoints) in [0, 1].
anim::Pose ComposeLsPose(const anim::Pose& q_rt, const anim::Pose& q_exp, std::span<const double> x,
                         const LsComposeOptions& options = {});

}  // namespace tandem::control
