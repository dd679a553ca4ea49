// The degrees of freedom Eq. 1 (second paper, §2.3) compares: per body, the joint's position and
// velocity, with global translation and heading left out so a clip matches wherever the
// character stands and whichever way it faces.
//
// Per body, 6 values: positions first (the pelvis: the world's up direction in its frame, which
// is its tilt and nothing of its heading; every other body: the rotation vector of its rotation
// from the body model's reference, relative to its parent), then velocities (the pelvis: its
// angular velocity in its own frame; every other body: its angular velocity relative to its
// parent, in its frame). Bodies in the body model's order, then one more value: the pelvis's
// height above the floor (FeatureSize).
//
// Departure: of global translation the height is kept. The paper leaves global translation out so
// a clip matches anywhere; but a character sitting with its legs folded and one crouching in a
// stride can have alike joints and tilt, and only the height tells a get-up from a walk. Clips and
// characters stand on the same floor (z = 0), so the height means the same for both.
//
// The weights w_n, w_m of Eq. 1 are per body: the trunk and hips over the wrists (the paper's
// example), scaled per clip by the scene file. They are normalized so that the position weights
// sum to one: s_i is then a weighted mean angle [rad] (plus the velocity part), the same scale on
// every rig, so one threshold means the same thing for any character.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/physics/world.h"

namespace tandem::controllers {

inline constexpr int kFeaturesPerBody = 6;

// (nbodies * 6 + 1): the bodies' features, then the pelvis's height above the floor [m].
inline int FeatureSize(const anim::BodyModel& body) {
  return body.num_bodies() * kFeaturesPerBody + 1;
}

struct SimilarityWeights {
  // per segment, the weight of its position; its velocity's is velocity_weight times that
  std::array<double, anim::kNumSegments> segment{};
  double velocity_weight = 0.1;  // [s] 1 rad/s of velocity counts as 0.1 rad of position
  double height_weight = 1.0;    // [rad/m] after normalization: 10 cm of height count as 0.1 rad
};

// The default weights: the pelvis's tilt 5; abdomen, thorax, thighs 1; shanks 0.6; upper arms
// 0.5; head, forearms 0.3; feet 0.2; hands 0.1.
SimilarityWeights DefaultSimilarityWeights();

// (FeatureSize) per-dimension weights of `body`'s features, normalized (see above).
std::vector<double> FeatureWeights(const anim::BodyModel& body, const SimilarityWeights& weights);

// Eq. 1's features of a state given as body frames and velocities (a sampled clip, a target).
void PoseFeatures(const anim::BodyModel& body, const physics::KinematicState& state,
                  std::span<double> out);

// The features of a simulated character: positions from its bodies, velocities from `joints`
// (World::GetStruckJointState: velocities[0] the pelvis's own angular velocity).
void PoseFeatures(const anim::BodyModel& body, const physics::KinematicState& bodies,
                  const physics::JointState& joints, std::span<double> out);

}  // namespace tandem::controllers
