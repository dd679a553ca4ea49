#include "tandem/anim/skeleton.h"

#include <algorithm>
#include <limits>
#include <unordered_set>

namespace tandem::anim {

std::string_view ChannelName(Channel c) {
  switch (c) {
    case Channel::kXposition:
      return "Xposition";
    case Channel::kYposition:
      return "Yposition";
    case Channel::kZposition:
      return "Zposition";
    case Channel::kXrotation:
      return "Xrotation";
    case Channel::kYrotation:
      return "Yrotation";
    case Channel::kZrotation:
      return "Zrotation";
  }
  return "?";
}

int Skeleton::num_channels() const {
  int n = 0;
  for (const auto& c : channels) n += static_cast<int>(c.size());
  return n;
}

int Skeleton::FindJoint(std::string_view name) const {
  for (int i = 0; i < num_joints(); ++i) {
    if (names[i] == name) return i;
  }
  return -1;
}

std::vector<int> Skeleton::Children(int joint) const {
  std::vector<int> out;
  for (int i = joint + 1; i < num_joints(); ++i) {
    if (parents[i] == joint) out.push_back(i);
  }
  return out;
}

bool Skeleton::Validate() const {
  const std::size_t n = names.size();
  if (n == 0 || parents.size() != n || rest_offsets.size() != n || channels.size() != n ||
      end_sites.size() != n) {
    return false;
  }
  if (parents[0] != -1) return false;
  for (std::size_t i = 1; i < n; ++i) {
    if (parents[i] < 0 || parents[i] >= static_cast<int>(i)) return false;
  }
  std::unordered_set<std::string_view> seen;
  for (const auto& name : names) {
    if (!seen.insert(name).second) return false;
  }
  return true;
}

std::vector<Vec3> RestPositions(const Skeleton& skeleton) {
  std::vector<Vec3> out(skeleton.num_joints());
  for (int i = 0; i < skeleton.num_joints(); ++i) {
    const int p = skeleton.parents[i];
    out[i] = (p < 0 ? Vec3::Zero() : out[p]) + skeleton.rest_offsets[i];
  }
  return out;
}

double RestHeight(const Skeleton& skeleton) {
  const std::vector<Vec3> positions = RestPositions(skeleton);
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (int i = 0; i < skeleton.num_joints(); ++i) {
    lo = std::min(lo, positions[i].z());
    hi = std::max(hi, positions[i].z());
    if (skeleton.end_sites[i]) {
      const double z = positions[i].z() + skeleton.end_sites[i]->z();
      lo = std::min(lo, z);
      hi = std::max(hi, z);
    }
  }
  return positions.empty() ? 0.0 : hi - lo;
}

}  // namespace tandem::anim
