#include "tandem/anim/velocity.h"

#include <algorithm>

#include "tandem/anim/kinematics.h"

namespace tandem::anim {

MotionVelocities ComputeVelocities(const Motion& motion) {
  const int nf = motion.num_frames;
  const int nj = motion.num_joints();
  MotionVelocities out{.num_frames = nf, .num_joints = nj};
  const std::size_t total = static_cast<std::size_t>(nf) * nj;
  out.linear_w.assign(total, Vec3::Zero());
  out.angular_w.assign(total, Vec3::Zero());
  out.angular_l.assign(total, Vec3::Zero());
  if (nf < 2) return out;

  const std::vector<Transform> world = ForwardKinematicsClip(motion);
  const auto local = motion.rotation_frames();
  for (int f = 0; f < nf; ++f) {
    // central difference inside, one-sided at the ends
    const int a = std::max(f - 1, 0);
    const int b = std::min(f + 1, nf - 1);
    const double inv_dt = motion.frame_rate / (b - a);
    for (int j = 0; j < nj; ++j) {
      const Transform& wa = world[a * nj + j];
      const Transform& wb = world[b * nj + j];
      const std::size_t k = static_cast<std::size_t>(f) * nj + j;
      out.linear_w[k] = (wb.translation - wa.translation) * inv_dt;
      // world angular velocity: q_b = exp(omega dt) q_a, so omega dt = log(q_b q_a^-1)
      out.angular_w[k] = QuatToRotationVector(wb.rotation * wa.rotation.conjugate()) * inv_dt;
      out.angular_l[k] = QuatToRotationVector(local(b, j) * local(a, j).conjugate()) * inv_dt;
    }
  }
  return out;
}

}  // namespace tandem::anim
