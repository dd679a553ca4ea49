// Forward kinematics: local joint transforms to world transforms.
#pragma once

#include <span>
#include <vector>

#include "tandem/anim/motion.h"
#include "tandem/core/math.h"

namespace tandem::anim {

// World transform of every joint of one pose. out_world has njoints elements; the local arrays
// are (njoints) each, in the skeleton's topological order.
void ForwardKinematics(const Skeleton& skeleton, std::span<const Vec3> translations_l,
                       std::span<const Quat> rotations_l, std::span<Transform> out_world);

std::vector<Transform> ForwardKinematics(const Skeleton& skeleton, const Pose& pose);

// World transforms of every joint in every frame: (num_frames x njoints), frame-major.
std::vector<Transform> ForwardKinematicsClip(const Motion& motion);

// World positions of the end sites of one FK result, in joint order (joints without one skipped).
std::vector<Vec3> EndSitePositions(const Skeleton& skeleton, std::span<const Transform> world);

// Axis-aligned bounds [m] of all joints and end sites over every frame of a motion.
struct Bounds {
  Vec3 min = Vec3::Constant(0.0);
  Vec3 max = Vec3::Constant(0.0);
};
Bounds MotionBounds(const Motion& motion);

}  // namespace tandem::anim
