#include "tandem/anim/loop.h"

#include <algorithm>
#include <cmath>

#include "tandem/anim/heading.h"
#include "tandem/anim/kinematics.h"

namespace tandem::anim {

Transform LoopDisplacement(const Motion& motion, int pelvis_joint) {
  if (motion.num_frames < 2) return Transform::Identity();
  const auto first = ForwardKinematics(motion.skeleton, motion.frame(0));
  const auto last = ForwardKinematics(motion.skeleton, motion.frame(motion.num_frames - 1));
  return HeadingFrame(last[pelvis_joint]) * HeadingFrame(first[pelvis_joint]).Inverse();
}

Transform MakeLoopable(Motion& motion, int pelvis_joint, double blend) {
  const Transform displacement = LoopDisplacement(motion, pelvis_joint);
  const int n = motion.num_frames;
  if (n < 3) return displacement;
  const int nj = motion.num_joints();
  const int window =
      std::clamp(static_cast<int>(std::lround(blend * motion.frame_rate)), 1, (n - 1) / 3);
  const int end = n - 1;
  const auto first_w = ForwardKinematics(motion.skeleton, motion.frame(0));
  const auto end_w = ForwardKinematics(motion.skeleton, motion.frame(end));
  // what the last frame must become: the first frame displaced. The pelvis gets there by a world
  // correction of the whole character (on joint 0, which some rigs keep still on the floor while
  // a joint below carries the travel), a turn about the last frame's pelvis and a shift; a
  // fraction w of it is w of the turn and w of the shift
  const Transform correction = displacement * first_w[pelvis_joint] * end_w[pelvis_joint].Inverse();
  const Vec3 pivot = end_w[pelvis_joint].translation;
  const Vec3 shift = correction.Apply(pivot) - pivot;
  const Vec3 root_turn = QuatToRotationVector(correction.rotation);
  // the joints below the pelvis turn (and, where the rig animates it, move) from their last
  // frame's local transform to their first's; the pelvis and the joints above it are moved by
  // the correction alone
  std::vector<bool> below(nj, false);
  for (int j = 0; j < nj; ++j) {
    const int p = motion.skeleton.parents[j];
    below[j] = p >= 0 && (p == pelvis_joint || below[p]);
  }
  auto t = motion.translation_frames();
  auto r = motion.rotation_frames();
  std::vector<Vec3> turns(nj), moves(nj);
  for (int j = 0; j < nj; ++j) {
    if (!below[j]) continue;
    turns[j] = QuatToRotationVector(r(end, j).conjugate() * r(0, j));
    moves[j] = t(0, j) - t(end, j);
  }
  for (int f = end - window + 1; f <= end; ++f) {
    const double x = static_cast<double>(f - (end - window)) / window;  // (0, 1]
    const double w = x * x * (3 - 2 * x);
    const Quat turn = RotationVectorToQuat(w * root_turn);
    const Transform partial{turn, pivot + w * shift - turn * pivot};
    const Transform root = partial * Transform{r(f, 0), t(f, 0)};
    r(f, 0) = root.rotation.normalized();
    t(f, 0) = root.translation;
    for (int j = 0; j < nj; ++j) {
      if (!below[j]) continue;
      r(f, j) = (r(f, j) * RotationVectorToQuat(w * turns[j])).normalized();
      t(f, j) += w * moves[j];
    }
  }
  return displacement;
}

Transform RepeatDisplacement(const Transform& displacement, int cycles) {
  Transform out = Transform::Identity();
  for (int k = 0; k < cycles; ++k) out = displacement * out;
  return out;
}

}  // namespace tandem::anim
