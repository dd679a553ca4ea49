// Skeleton: the joint hierarchy of a character or a capture.
//
// Joints are stored in topological order: parents[i] < i for every joint but the root (joint 0,
// parent -1), so forward kinematics is one forward loop. All lengths are in metres in the world
// convention (Z up); file conventions are converted in io/.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/core/math.h"

namespace tandem::anim {

// One animated degree of freedom as a BVH file lists it.
enum class Channel : std::uint8_t {
  kXposition,
  kYposition,
  kZposition,
  kXrotation,
  kYrotation,
  kZrotation,
};

inline bool IsPositionChannel(Channel c) { return c <= Channel::kZposition; }
// Coordinate axis of a channel: 0 = X, 1 = Y, 2 = Z.
inline int ChannelAxis(Channel c) { return static_cast<int>(c) % 3; }
// The channel's name as BVH spells it ("Xposition", ..., "Zrotation").
std::string_view ChannelName(Channel c);

struct Skeleton {
  std::vector<std::string> names;  // (njoints) unique joint names
  std::vector<int> parents;        // (njoints) parent index, -1 for the root
  std::vector<Vec3> rest_offsets;  // (njoints) [m] joint origin in its parent's frame at rest
  // (njoints) channels per joint, in file order; the I/O layout of one frame of a motion.
  std::vector<std::vector<Channel>> channels;
  // (njoints) [m] offset of the joint's End Site (the tip of a leaf bone), if it has one.
  std::vector<std::optional<Vec3>> end_sites;

  int num_joints() const { return static_cast<int>(names.size()); }
  // Total channels of one frame (the numbers per BVH frame line).
  int num_channels() const;
  // Index of the joint with this name, or -1.
  int FindJoint(std::string_view name) const;
  // Children of a joint, in index order.
  std::vector<int> Children(int joint) const;
  // True if the arrays agree in size, the order is topological and names are unique.
  [[nodiscard]] bool Validate() const;
};

// World positions of every joint at rest, root at its rest offset.
std::vector<Vec3> RestPositions(const Skeleton& skeleton);

// Vertical (Z) extent of the rest pose including end sites [m]: the standing height of a skeleton
// whose rest pose stands upright.
double RestHeight(const Skeleton& skeleton);

}  // namespace tandem::anim
