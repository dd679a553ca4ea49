#include <algorithm>
#include <cmath>

#include "tandem/anim/kinematics.h"
#include "tandem/anim/sampling.h"
#include "tandem/physics/world.h"

namespace tandem::physics {

void MoveKinematicState(const Transform& move, KinematicState& s) {
  for (Transform& b : s.bodies_w) b = move * b;
  for (auto* v : {&s.linear_velocities_w, &s.angular_velocities_w, &s.com_accelerations_w,
                  &s.angular_accelerations_w}) {
    for (Vec3& x : *v) x = move.rotation * x;
  }
}

void StopKinematicState(KinematicState& s) {
  for (auto* v : {&s.linear_velocities_w, &s.angular_velocities_w, &s.com_accelerations_w,
                  &s.angular_accelerations_w}) {
    std::fill(v->begin(), v->end(), Vec3::Zero());
  }
}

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

// The frames apart that differences span: a 30 Hz frame's time, at least one frame.
int Stencil(const anim::Motion& motion) {
  return std::max(1, static_cast<int>(std::lround(motion.frame_rate / 30.0)));
}

// The body transforms at frame g (clamped to the clip), from the cache when they were computed
// for a neighbouring frame's state: the frames f - s .. f + 1 + s two neighbouring states need
// (s <= 7, the stencil) fall in distinct slots.
const std::vector<Transform>& KinematicTrack::FrameBodies(const anim::BodyModel& model,
                                                          const anim::Motion& motion, int g) {
  g = std::clamp(g, 0, std::max(motion.num_frames - 1, 0));
  CachedBodies& slot = cache_[static_cast<std::size_t>(g) % cache_.size()];
  if (slot.frame != g) {
    anim::SampleMotion(motion, g / motion.frame_rate, pose_);
    slot.bodies = anim::BodyTransforms(model, anim::ForwardKinematics(motion.skeleton, pose_));
    slot.frame = g;
  }
  return slot.bodies;
}

// The state at frame f with the frame-level differences: velocities central over f - 1 and
// f + 1 (one-sided at the clip's ends), accelerations by second differences (zero at the ends).
// Interpolated between frames these are the smooth motion through the frames; differences over a
// short h (SampleKinematicState) would instead see the kinks of frame-to-frame slerp, and an
// acceleration spike at a frame spread over the whole frame interval would overshoot.
void KinematicTrack::FrameState(const anim::BodyModel& model, const anim::Motion& motion, int f,
                                KinematicState& s) {
  const int last = std::max(motion.num_frames - 1, 0);
  const int n = model.num_bodies();
  s.bodies_w = FrameBodies(model, motion, f);
  s.linear_velocities_w.assign(n, Vec3::Zero());
  s.angular_velocities_w.assign(n, Vec3::Zero());
  s.com_accelerations_w.assign(n, Vec3::Zero());
  s.angular_accelerations_w.assign(n, Vec3::Zero());
  if (last == 0) return;
  const int stencil = std::min(Stencil(motion), 7);
  const int f0 = std::max(f - stencil, 0), f1 = std::min(f + stencil, last);
  const std::vector<Transform>& before = FrameBodies(model, motion, f0);
  const std::vector<Transform>& after = FrameBodies(model, motion, f1);
  const double h0 = (f - f0) / motion.frame_rate, h1 = (f1 - f) / motion.frame_rate;
  const double span = h0 + h1;
  const bool central = f0 < f && f < f1;
  for (int b = 0; b < n; ++b) {
    s.linear_velocities_w[b] = (after[b].translation - before[b].translation) / span;
    s.angular_velocities_w[b] =
        QuatToRotationVector(after[b].rotation * before[b].rotation.conjugate()) / span;
    if (!central) continue;
    // second differences, on an uneven stencil near the clip's ends
    const Vec3& com = model.bodies[b].com;
    const Vec3 c0 = before[b].Apply(com), c = s.bodies_w[b].Apply(com), c1 = after[b].Apply(com);
    s.com_accelerations_w[b] = 2.0 * ((c1 - c) / h1 - (c - c0) / h0) / span;
    const Vec3 w0 =
        QuatToRotationVector(s.bodies_w[b].rotation * before[b].rotation.conjugate()) / h0;
    const Vec3 w1 =
        QuatToRotationVector(after[b].rotation * s.bodies_w[b].rotation.conjugate()) / h1;
    s.angular_accelerations_w[b] = 2.0 * (w1 - w0) / span;
  }
}

void KinematicTrack::Sample(const anim::BodyModel& model, const anim::Motion& motion, double t,
                            KinematicState& out) {
  const int last = std::max(motion.num_frames - 1, 0);
  const double position = std::clamp(t, 0.0, motion.duration()) * motion.frame_rate;
  const int frame = std::clamp(static_cast<int>(std::floor(position)), 0, last);
  const double u = frame < last ? std::clamp(position - frame, 0.0, 1.0) : 0.0;
  if (frame != frame_) {
    if (frame_ >= 0 && frame == frame_ + 1) {
      std::swap(before_, after_);
    } else {
      FrameState(model, motion, frame, before_);
    }
    FrameState(model, motion, std::min(frame + 1, last), after_);
    frame_ = frame;
  }
  const int n = static_cast<int>(before_.bodies_w.size());
  const auto blend = [u](const std::vector<Vec3>& a, const std::vector<Vec3>& b,
                         std::vector<Vec3>& to) {
    to.resize(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) to[i] = (1 - u) * a[i] + u * b[i];
  };
  out.bodies_w.resize(n);
  for (int b = 0; b < n; ++b) {
    // nlerp: between neighbouring frames a body turns by little (0.1 rad at most in the shared
    // captures), where nlerp differs from slerp by under 1e-4 rad and needs no acos or sin
    const Quat& qa = before_.bodies_w[b].rotation;
    const Quat& qb = after_.bodies_w[b].rotation;
    const double sign = qa.coeffs().dot(qb.coeffs()) < 0 ? -1.0 : 1.0;
    Quat q;
    q.coeffs() = (1 - u) * qa.coeffs() + (sign * u) * qb.coeffs();
    q.normalize();
    out.bodies_w[b] = Transform{
        q, (1 - u) * before_.bodies_w[b].translation + u * after_.bodies_w[b].translation};
  }
  blend(before_.linear_velocities_w, after_.linear_velocities_w, out.linear_velocities_w);
  blend(before_.angular_velocities_w, after_.angular_velocities_w, out.angular_velocities_w);
  blend(before_.com_accelerations_w, after_.com_accelerations_w, out.com_accelerations_w);
  blend(before_.angular_accelerations_w, after_.angular_accelerations_w,
        out.angular_accelerations_w);
}

}  // namespace tandem::physics
