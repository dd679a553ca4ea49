#include "tandem/anim/kinematics.h"
#include "tandem/anim/sampling.h"
#include "tandem/physics/world.h"

namespace tandem::physics {

KinematicState SampleKinematicState(const anim::BodyModel& model, const anim::Motion& motion,
                                    double t, double h) {
  const double t0 = std::max(0.0, t - h);
  const double t1 = std::min(motion.duration(), t + h);
  const auto bodies_at = [&](double time) {
    return anim::BodyTransforms(
        model, anim::ForwardKinematics(motion.skeleton, anim::SampleMotion(motion, time)));
  };
  KinematicState s;
  s.bodies_w = bodies_at(t);
  const int n = model.num_bodies();
  s.linear_velocities_w.assign(n, Vec3::Zero());
  s.angular_velocities_w.assign(n, Vec3::Zero());
  if (t1 - t0 <= 0) return s;
  const auto before = bodies_at(t0);
  const auto after = bodies_at(t1);
  const double inv_dt = 1.0 / (t1 - t0);
  s.com_accelerations_w.assign(n, Vec3::Zero());
  s.angular_accelerations_w.assign(n, Vec3::Zero());
  const double h0 = t - t0;
  const double h1 = t1 - t;
  const bool central = h0 > 0 && h1 > 0;
  for (int b = 0; b < n; ++b) {
    s.linear_velocities_w[b] = (after[b].translation - before[b].translation) * inv_dt;
    s.angular_velocities_w[b] =
        QuatToRotationVector(after[b].rotation * before[b].rotation.conjugate()) * inv_dt;
    if (!central) continue;
    // second differences on a possibly uneven stencil (near the clip's ends)
    const Vec3& com = model.bodies[b].com;
    const Vec3 c0 = before[b].Apply(com), c = s.bodies_w[b].Apply(com), c1 = after[b].Apply(com);
    s.com_accelerations_w[b] = 2.0 * ((c1 - c) / h1 - (c - c0) / h0) / (h0 + h1);
    const Vec3 w0 =
        QuatToRotationVector(s.bodies_w[b].rotation * before[b].rotation.conjugate()) / h0;
    const Vec3 w1 =
        QuatToRotationVector(after[b].rotation * s.bodies_w[b].rotation.conjugate()) / h1;
    s.angular_accelerations_w[b] = 2.0 * (w1 - w0) / (h0 + h1);
  }
  return s;
}

}  // namespace tandem::physics
