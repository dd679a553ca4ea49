#include "tandem/anim/kinematics.h"

#include <algorithm>

#include "tandem/core/assert.h"

namespace tandem::anim {

void ForwardKinematics(const Skeleton& skeleton, std::span<const Vec3> translations_l,
                       std::span<const Quat> rotations_l, std::span<Transform> out_world) {
  const int n = skeleton.num_joints();
  TANDEM_ASSERT(static_cast<int>(translations_l.size()) == n &&
                    static_cast<int>(rotations_l.size()) == n &&
                    static_cast<int>(out_world.size()) == n,
                "FK arrays must have one element per joint");
  // parents come before children, so one pass suffices
  for (int i = 0; i < n; ++i) {
    const int p = skeleton.parents[i];
    if (p < 0) {
      out_world[i] = Transform{rotations_l[i], translations_l[i]};
    } else {
      const Transform& parent = out_world[p];
      out_world[i] = Transform{parent.rotation * rotations_l[i],
                               parent.rotation * translations_l[i] + parent.translation};
    }
  }
}

std::vector<Transform> ForwardKinematics(const Skeleton& skeleton, const Pose& pose) {
  std::vector<Transform> world(skeleton.num_joints());
  ForwardKinematics(skeleton, pose.translations, pose.rotations, world);
  return world;
}

std::vector<Transform> ForwardKinematicsClip(const Motion& motion) {
  const std::size_t n = motion.num_joints();
  std::vector<Transform> world(motion.num_frames * n);
  const auto t = motion.translation_frames();
  const auto r = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    ForwardKinematics(motion.skeleton, t[f], r[f], std::span(world).subspan(f * n, n));
  }
  return world;
}

std::vector<Vec3> EndSitePositions(const Skeleton& skeleton, std::span<const Transform> world) {
  std::vector<Vec3> out;
  for (int i = 0; i < skeleton.num_joints(); ++i) {
    if (skeleton.end_sites[i]) out.push_back(world[i].Apply(*skeleton.end_sites[i]));
  }
  return out;
}

Bounds MotionBounds(const Motion& motion) {
  const std::size_t n = motion.num_joints();
  if (motion.num_frames == 0 || n == 0) return {};
  Bounds b{Vec3::Constant(std::numeric_limits<double>::infinity()),
           Vec3::Constant(-std::numeric_limits<double>::infinity())};
  std::vector<Transform> world(n);
  const auto t = motion.translation_frames();
  const auto r = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    ForwardKinematics(motion.skeleton, t[f], r[f], world);
    for (std::size_t j = 0; j < n; ++j) {
      b.min = b.min.cwiseMin(world[j].translation);
      b.max = b.max.cwiseMax(world[j].translation);
      if (motion.skeleton.end_sites[j]) {
        const Vec3 tip = world[j].Apply(*motion.skeleton.end_sites[j]);
        b.min = b.min.cwiseMin(tip);
        b.max = b.max.cwiseMax(tip);
      }
    }
  }
  return b;
}

}  // namespace tandem::anim
