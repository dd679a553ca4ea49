#include "tandem/supervisor/blend.h"

#include <algorithm>
#include <utility>

#include "tandem/core/assert.h"

namespace tandem::supervisor {
namespace {

// Local rotation of body b relative to its parent and its angular velocity relative to the
// parent, in its own frame.
Quat Local(const anim::BodyModel& body, const physics::KinematicState& s, int b) {
  return s.bodies_w[body.bodies[b].parent].rotation.conjugate() * s.bodies_w[b].rotation;
}
Vec3 LocalSpin(const anim::BodyModel& body, const physics::KinematicState& s, int b) {
  const int p = body.bodies[b].parent;
  return s.bodies_w[b].rotation.conjugate() *
         (s.angular_velocities_w[b] - s.angular_velocities_w[p]);
}

}  // namespace

void PoseBlend::Start(const anim::BodyModel& body, const physics::KinematicState& source,
                      const physics::KinematicState& target, double duration, BlendCurve curve) {
  TANDEM_ASSERT(duration > 0 && source.bodies_w.size() == body.bodies.size() &&
                    target.bodies_w.size() == body.bodies.size(),
                "a blend of the body model's bodies");
  running_ = true;
  duration_ = duration;
  curve_ = curve;
  root_position_ = source.bodies_w[0].translation - target.bodies_w[0].translation;
  root_velocity_ = source.linear_velocities_w[0] - target.linear_velocities_w[0];
  root_rotation_ =
      QuatToRotationVector(source.bodies_w[0].rotation * target.bodies_w[0].rotation.conjugate());
  root_spin_ = source.angular_velocities_w[0] - target.angular_velocities_w[0];
  const int n = body.num_bodies();
  local_rotation_.assign(n, Vec3::Zero());
  local_spin_.assign(n, Vec3::Zero());
  for (int b = 1; b < n; ++b) {
    local_rotation_[b] =
        QuatToRotationVector(Local(body, target, b).conjugate() * Local(body, source, b));
    local_spin_[b] = LocalSpin(body, source, b) - LocalSpin(body, target, b);
  }
  last_ = source.bodies_w;
}

void PoseBlend::Apply(const anim::BodyModel& body, double elapsed, double dt,
                      physics::KinematicState& target) {
  if (!running_) return;
  const double tau = std::clamp(elapsed / duration_, 0.0, 1.0);
  // weights of the offset and of its velocity (cubic Hermite: h00 and T h10)
  double w = 1 - tau, wv = 0;
  if (curve_ == BlendCurve::kSpline) {
    w = 2 * tau * tau * tau - 3 * tau * tau + 1;
    wv = duration_ * (tau * tau * tau - 2 * tau * tau + tau);
  }
  const int n = body.num_bodies();
  std::vector<Transform>& bodies = target.bodies_w;
  // the target's local frames before they are changed, parents first
  Transform root = bodies[0];
  root.translation += w * root_position_ + wv * root_velocity_;
  root.rotation = RotationVectorToQuat(w * root_rotation_ + wv * root_spin_) * root.rotation;
  std::vector<Transform>& out = scratch_;
  out.resize(n);
  out[0] = root;
  for (int b = 1; b < n; ++b) {
    const int p = body.bodies[b].parent;
    const Transform local = bodies[p].Inverse() * bodies[b];
    const Quat offset = RotationVectorToQuat(w * local_rotation_[b] + wv * local_spin_[b]);
    out[b] = out[p] * Transform{(local.rotation * offset).normalized(), local.translation};
  }
  if (dt > 0 && last_.size() == out.size()) {
    for (int b = 0; b < n; ++b) {
      target.linear_velocities_w[b] = (out[b].translation - last_[b].translation) / dt;
      target.angular_velocities_w[b] =
          QuatToRotationVector(out[b].rotation * last_[b].rotation.conjugate()) / dt;
    }
    // accelerations of the blended motion are not the target's: no feed-forward of them
    for (auto* a : {&target.com_accelerations_w, &target.angular_accelerations_w}) {
      std::fill(a->begin(), a->end(), Vec3::Zero());
    }
  }
  bodies = out;
  std::swap(last_, scratch_);
}

}  // namespace tandem::supervisor
