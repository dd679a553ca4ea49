// Small skeletons and motions authored in code, with known answers, for tests.
#pragma once

#include "tandem/anim/motion.h"

namespace tandem::testing {

// A three-joint chain: root at the origin, "upper" 1 m along +X, "lower" 0.5 m along +X from it,
// with an End Site 0.25 m further. Channels: root 6 (ZXY rotation order), the others 3 (ZXY).
inline anim::Skeleton ChainSkeleton() {
  using anim::Channel;
  anim::Skeleton s;
  s.names = {"root", "upper", "lower"};
  s.parents = {-1, 0, 1};
  s.rest_offsets = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, 0, 0)};
  const std::vector<Channel> rot = {Channel::kZrotation, Channel::kXrotation, Channel::kYrotation};
  std::vector<Channel> root = {Channel::kXposition, Channel::kYposition, Channel::kZposition};
  root.insert(root.end(), rot.begin(), rot.end());
  s.channels = {root, rot, rot};
  s.end_sites = {std::nullopt, std::nullopt, Vec3(0.25, 0, 0)};
  return s;
}

}  // namespace tandem::testing
