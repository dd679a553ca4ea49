#include "tandem/cipc/interaction.h"

#include <algorithm>

namespace tandem::cipc {

LocalFrame MakeLocalFrame(const Vec2& self, const Vec2& other, const Vec2& fallback) {
  // v_f = norm(x_other − x_self)  (Eq. 1); v_l = v_f turned +90° about Z
  LocalFrame frame;
  const Vec2 delta = other - self;
  frame.distance = delta.norm();
  frame.forward = frame.distance > 1e-9 ? Vec2(delta / frame.distance) : fallback.normalized();
  frame.lateral = Vec2(-frame.forward.y(), frame.forward.x());
  return frame;
}

DesiredMotion InteractionControl(const InteractionGains& gains, const InteractionParams& params,
                                 const LocalFrame& frame, const Vec2& velocity) {
  DesiredMotion out;
  // α = k1 (d − d̂) + k2  (Eq. 4, sign as in docs/cipc.md)
  out.alpha =
      gains.distance * (frame.distance - params.desired_distance) + params.feedforward_forward;
  // θ̇ = (v · v_l) / r, r = d/2  (Section 4.3); β = k3 (θ̂̇ − θ̇) + k4  (Eq. 5)
  const double radius = std::max(0.5 * frame.distance, gains.min_radius);
  out.angular_velocity = velocity.dot(frame.lateral) / radius;
  out.beta = gains.angular * (params.desired_angular_velocity - out.angular_velocity) +
             params.feedforward_lateral;
  // x̂̇ = α v_f + β v_l  (Eq. 2)
  out.velocity = out.alpha * frame.forward + out.beta * frame.lateral;
  const double speed = out.velocity.norm();
  if (speed > gains.max_speed) out.velocity *= gains.max_speed / speed;
  return out;
}

}  // namespace tandem::cipc
