#include "tandem/anim/sampling.h"

#include <algorithm>
#include <cmath>

#include "tandem/core/assert.h"

namespace tandem::anim {

void SampleMotion(const Motion& motion, double t, Pose& out) {
  TANDEM_ASSERT(motion.num_frames > 0, "cannot sample an empty motion");
  const std::size_t n = motion.num_joints();
  out.translations.resize(n);
  out.rotations.resize(n);

  // frame index and blend weight; clamp so times outside the clip hold the end poses
  const double x = std::clamp(t * motion.frame_rate, 0.0, double(motion.num_frames - 1));
  const int f0 = std::min(static_cast<int>(std::floor(x)), motion.num_frames - 1);
  const int f1 = std::min(f0 + 1, motion.num_frames - 1);
  const double w = x - f0;

  const auto tr = motion.translation_frames();
  const auto rot = motion.rotation_frames();
  for (std::size_t j = 0; j < n; ++j) {
    out.translations[j] = (1.0 - w) * tr(f0, j) + w * tr(f1, j);
    // Eigen's slerp takes the shortest arc, so q and -q in neighbouring frames do not spin
    out.rotations[j] = w == 0.0 ? rot(f0, j) : rot(f0, j).slerp(w, rot(f1, j)).normalized();
  }
}

Pose SampleMotion(const Motion& motion, double t) {
  Pose pose;
  SampleMotion(motion, t, pose);
  return pose;
}

Motion ResampleMotion(const Motion& motion, double frame_rate) {
  TANDEM_ASSERT(frame_rate > 0.0, "frame rate must be positive");
  Motion out{.skeleton = motion.skeleton, .frame_rate = frame_rate};
  // a thousandth of a frame of tolerance: file frame times such as 0.0333333 are not exactly 1/30
  const int count = static_cast<int>(std::floor(motion.duration() * frame_rate + 1e-3)) + 1;
  out.translations.reserve(static_cast<std::size_t>(count) * motion.num_joints());
  out.rotations.reserve(static_cast<std::size_t>(count) * motion.num_joints());
  Pose pose;
  for (int f = 0; f < count; ++f) {
    SampleMotion(motion, f / frame_rate, pose);
    out.AppendFrame(pose);
  }
  return out;
}

Motion ExtractRange(const Motion& motion, double start, double end) {
  TANDEM_ASSERT(motion.num_frames > 0, "cannot cut an empty motion");
  const int last = motion.num_frames - 1;
  const int f0 = std::clamp(static_cast<int>(std::ceil(start * motion.frame_rate - 1e-3)), 0, last);
  const int f1 = std::clamp(static_cast<int>(std::floor(end * motion.frame_rate + 1e-3)), f0, last);
  Motion out{.skeleton = motion.skeleton, .frame_rate = motion.frame_rate};
  const std::size_t n = motion.num_joints();
  out.num_frames = f1 - f0 + 1;
  out.translations.assign(motion.translations.begin() + f0 * n,
                          motion.translations.begin() + (f1 + 1) * n);
  out.rotations.assign(motion.rotations.begin() + f0 * n, motion.rotations.begin() + (f1 + 1) * n);
  return out;
}

}  // namespace tandem::anim
