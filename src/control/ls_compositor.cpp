#include "tandem/control/ls_compositor.h"

#include <algorithm>
#include <cmath>

#include "tandem/core/assert.h"

namespace tandem::control {

std::vector<double> LsWeights(const anim::Skeleton& skeleton, std::span<const int> effector_joints,
                              std::span<const std::uint8_t> performer_constrained,
                              std::span<const std::uint8_t> character_constrained) {
  const int n = skeleton.num_joints();
  TANDEM_ASSERT(performer_constrained.size() == effector_joints.size() &&
                    character_constrained.size() == effector_joints.size(),
                "one constraint state per effector");
  // the value of each effector's branch: S_c^u ∩ S_f^vc
  std::vector<double> sum(n, 0.0);  // over the effectors at or below each joint
  std::vector<int> count(n, 0);
  std::vector<int> own(n, -1);  // effector whose joint this is
  for (std::size_t e = 0; e < effector_joints.size(); ++e) {
    const int j = effector_joints[e];
    TANDEM_ASSERT(j >= 0 && j < n, "effector joint in range");
    own[j] = static_cast<int>(e);
    const double value = performer_constrained[e] && !character_constrained[e] ? 1.0 : 0.0;
    // every joint on the chain to the root is on this effector's branch
    for (int a = j; a >= 0; a = skeleton.parents[a]) {
      sum[a] += value;
      ++count[a];
    }
  }
  std::vector<double> x(n, 0.0);
  std::vector<int> nearest_effector(n, -1);  // the effector at or above each joint, if any
  for (int j = 0; j < n; ++j) {              // parents come first
    const int p = skeleton.parents[j];
    nearest_effector[j] = own[j] >= 0 ? own[j] : (p >= 0 ? nearest_effector[p] : -1);
    if (nearest_effector[j] >= 0 && own[j] < 0) {
      x[j] = x[effector_joints[nearest_effector[j]]];  // below an effector: its value
    } else if (count[j] > 0) {
      x[j] = sum[j] / count[j];  // where branches meet: their mean
    }
  }
  return x;
}

void SmoothLsWeights(std::span<double> x, std::span<const double> target, double dt,
                     double halflife) {
  TANDEM_ASSERT(x.size() == target.size(), "x and target have one value per joint");
  TANDEM_ASSERT(dt >= 0 && halflife >= 0, "dt and halflife >= 0");
  const double gain = halflife > 0 ? 1.0 - std::exp2(-dt / halflife) : 1.0;
  for (std::size_t i = 0; i < x.size(); ++i) x[i] += gain * (target[i] - x[i]);
}

anim::Pose ComposeLsPose(const anim::Pose& q_rt, const anim::Pose& q_exp, std::span<const double> x,
                         const LsComposeOptions& options) {
  TANDEM_ASSERT(q_rt.num_joints() == q_exp.num_joints() &&
                    x.size() == static_cast<std::size_t>(q_rt.num_joints()),
                "poses of one skeleton and one x per joint");
  anim::Pose out = q_rt;
  for (int j = 0; j < q_rt.num_joints(); ++j) {
    const double w = std::clamp(x[j], 0.0, 1.0);
    out.rotations[j] = q_rt.rotations[j].slerp(w, q_exp.rotations[j]).normalized();
    if (j > 0 || options.blend_root_translation) {
      out.translations[j] = (1 - w) * q_rt.translations[j] + w * q_exp.translations[j];
    }
  }
  return out;
}

}  // namespace tandem::control
