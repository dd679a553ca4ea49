#include "tandem/anim/motion.h"

#include "tandem/core/assert.h"

namespace tandem::anim {

Pose RestPose(const Skeleton& skeleton) {
  Pose pose;
  pose.translations = skeleton.rest_offsets;
  pose.rotations.assign(skeleton.num_joints(), Quat::Identity());
  return pose;
}

Span2D<const Vec3> Motion::translation_frames() const {
  return {translations.data(), static_cast<std::size_t>(num_frames),
          static_cast<std::size_t>(num_joints())};
}
Span2D<const Quat> Motion::rotation_frames() const {
  return {rotations.data(), static_cast<std::size_t>(num_frames),
          static_cast<std::size_t>(num_joints())};
}
Span2D<Vec3> Motion::translation_frames() {
  return {translations.data(), static_cast<std::size_t>(num_frames),
          static_cast<std::size_t>(num_joints())};
}
Span2D<Quat> Motion::rotation_frames() {
  return {rotations.data(), static_cast<std::size_t>(num_frames),
          static_cast<std::size_t>(num_joints())};
}

Pose Motion::frame(int index) const {
  TANDEM_ASSERT(index >= 0 && index < num_frames, "frame index out of range");
  const auto t = translation_frames()[index];
  const auto r = rotation_frames()[index];
  return Pose{{t.begin(), t.end()}, {r.begin(), r.end()}};
}

void Motion::AppendFrame(const Pose& pose) {
  TANDEM_ASSERT(pose.num_joints() == num_joints() &&
                    static_cast<int>(pose.translations.size()) == num_joints(),
                "pose does not match the skeleton");
  translations.insert(translations.end(), pose.translations.begin(), pose.translations.end());
  rotations.insert(rotations.end(), pose.rotations.begin(), pose.rotations.end());
  ++num_frames;
}

Motion MakeRestMotion(const Skeleton& skeleton, double frame_rate, int num_frames) {
  Motion motion{.skeleton = skeleton, .frame_rate = frame_rate};
  const Pose rest = RestPose(skeleton);
  motion.translations.reserve(static_cast<std::size_t>(num_frames) * skeleton.num_joints());
  motion.rotations.reserve(static_cast<std::size_t>(num_frames) * skeleton.num_joints());
  for (int f = 0; f < num_frames; ++f) motion.AppendFrame(rest);
  return motion;
}

}  // namespace tandem::anim
