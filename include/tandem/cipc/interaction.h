// The interaction controller of the coupled inverted pendulums on carts (CIPC):
// coupled-inverted-pendulum.txt, Section 4.2-4.3, Eqs. 1, 2, 4 and 5.
#pragma once

#include "tandem/core/math.h"

namespace tandem::cipc {

using Vec2 = Eigen::Vector2d;

// The local frame of one character (Eq. 1): forward v_f points from its COM to the partner's,
// lateral v_l is v_f turned +90° about the vertical (Z up). Ground plane, unit vectors.
struct LocalFrame {
  Vec2 forward = Vec2::UnitX();  // v_f
  Vec2 lateral = Vec2::UnitY();  // v_l
  double distance = 0;           // d [m] = ‖x_other − x_self‖
};

// Eq. 1. If the two COMs coincide (d < 1e-9 m) the forward axis falls back to `fallback`.
LocalFrame MakeLocalFrame(const Vec2& self, const Vec2& other,
                          const Vec2& fallback = Vec2::UnitX());

// Gains of Eqs. 4-5, shared by both characters.
struct InteractionGains {
  double distance = 1.0;  // k1 [1/s] > 0: distance error feedback along v_f
  double angular = 0.5;   // k3 [m] > 0: angular velocity error feedback along v_l
  // [m] lower bound of r = d/2 in θ̇ = (v · v_l) / r. Close partners (salsa: 0.26 m) would
  // otherwise feed the pendulum's own lateral velocity back into its reference with a gain k3/r
  // near 4, where the LQR loop has almost no margin left (unstable from about 6)
  double min_radius = 0.4;
  // [m/s] bound on |x̂̇|: a large distance error must not ask a pendulum to lean so far that it
  // falls (the LQR is linear); human COMs stay well below it
  double max_speed = 2.5;
};

// One character's interaction parameters at one time (the keyframed quantities of Eq. 6).
struct InteractionParams {
  double desired_distance = 1.0;          // d̂ [m]
  double desired_angular_velocity = 0.0;  // θ̂̇ [rad/s]; > 0: each moves to its own left (v_l),
                                          // so the pair turns clockwise seen from above
  double feedforward_forward = 0.0;       // k2 [m/s], along v_f
  double feedforward_lateral = 0.0;       // k4 [m/s], along v_l
};

// Speeds along the local frame and the desired velocity (Eqs. 2, 4, 5) of one character.
struct DesiredMotion {
  double alpha = 0;              // α [m/s] along v_f (Eq. 4)
  double beta = 0;               // β [m/s] along v_l (Eq. 5)
  double angular_velocity = 0;   // θ̇ [rad/s], the current one, (v · v_l) / r with r = d/2
  Vec2 velocity = Vec2::Zero();  // x̂̇ = α v_f + β v_l [m/s] (Eq. 2)
};

// Eqs. 4, 5 and 2 for a character whose COM moves at `velocity` [m/s].
//   α = k1 (d − d̂) + k2       (Eq. 4; the paper prints d̂ − d, see docs/cipc.md: with v_f towards
//                              the partner, k1 > 0 on d − d̂ is the sign that closes the gap)
//   β = k3 (θ̂̇ − θ̇) + k4,  θ̇ = (v · v_l) / r,  r = max(d/2, min_radius)   (Eq. 5)
// The paper writes θ̇ = β / r, which would make β depend on itself; we read it as the lateral
// speed the pendulum actually has (β once the LQR has caught up). x̂̇ is clipped to max_speed.
DesiredMotion InteractionControl(const InteractionGains& gains, const InteractionParams& params,
                                 const LocalFrame& frame, const Vec2& velocity);

}  // namespace tandem::cipc
