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
  for (int b = 0; b < n; ++b) {
    s.linear_velocities_w[b] = (after[b].translation - before[b].translation) * inv_dt;
    s.angular_velocities_w[b] =
        QuatToRotationVector(after[b].rotation * before[b].rotation.conjugate()) * inv_dt;
  }
  return s;
}

}  // namespace tandem::physics
