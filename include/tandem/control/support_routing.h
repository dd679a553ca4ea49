// The KD servos' wrenches realized through a character's supports (ours; docs/kd-control.md).
//
// Eq. 5 puts f_K on each body from outside the character: a force no muscle makes and no contact
// bears, which holds a character up however its feet meet the floor (an invisible support). The
// paper's own reading of Eq. 8 is that f_K "stands in for the ground reactions": SupportRouter
// makes the ground produce it. A wrench W on body b is exactly (by the Jacobian transpose of the
// free-floating tree) the joint torques (c_b - p_j) x f + t on the joints from b to the pelvis,
// plus W moved to the pelvis; the pelvis's sum of them is the net wrench the character needs from
// outside. Through a chain to a body the ground holds, the same torques ask the ground for it:
// the router routes each support's share of the net wrench down its chain, as much of it as the
// contact can bear, that is while the support still presses (normal force >= 0), the share stays
// in its friction cone, and its centre of pressure stays where it touches. What the supports
// cannot bear is the residual: a wrench at the pelvis from outside, reported (and applied by the
// caller, so the character still follows), the honest measure of how much it was held up.
//
// Usage:
//   SupportRouter router(body_model);
//   each step: router.Route(wrenches, state, supports, friction, routed);
//              apply routed.joint_torques_w to the joints and the residual to the pelvis
#pragma once

#include <array>
#include <span>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/control/cartesian_servo.h"
#include "tandem/physics/world.h"

namespace tandem::control {

// A body the character stands on, hangs from or leans on, this step.
struct Support {
  int body = -1;
  double load = 0;  // [N] normal force its contacts press with (smoothed over a few steps)
  // held by a grip (points_w then holds its anchor alone): bears any force through the anchor,
  // but no torque about it (the grip turns freely there, as a hand on a bar does)
  bool grip = false;
  // [m] where it touches (world, on the contact surface), at most 8; a grip's anchor
  std::vector<Vec3> points_w;
};

struct RoutedWrenches {
  std::vector<Vec3> joint_torques_w;  // (nbodies) [N m] world, on each body's joint to its parent
  Vec3 residual_force_w = Vec3::Zero();   // [N] at the pelvis's centre of mass, from outside
  Vec3 residual_torque_w = Vec3::Zero();  // [N m]
};

class SupportRouter {
 public:
  explicit SupportRouter(const anim::BodyModel& model);

  // `wrenches` (nbodies): each body's servo force at its centre of mass and torque (world).
  // `supports`: what the character touches; grips bear all when there are any, the ground's
  // supports share by how near the centre of mass is over each, each up to its load's part of
  // `full_load` [N] (a support pressing with that much or more takes its whole share).
  // `friction` is the contacts' coefficient. Writes `out` (its vectors resized).
  void Route(std::span<const Wrench> wrenches, const physics::CharacterState& state,
             std::span<const Support> supports, double friction, double full_load,
             RoutedWrenches& out);

 private:
  int n_ = 0;
  std::vector<double> weights_;  // scratch: each support's share before normalising
  // the joints from body a to body b: (child body, +1 when a is on the child's side, else -1)
  std::vector<std::vector<std::pair<int, int>>> path_;  // (nbodies x nbodies)
  const std::vector<std::pair<int, int>>& Path(int from, int to) const {
    return path_[static_cast<std::size_t>(from) * n_ + to];
  }
};

// The point of the convex hull of `points` (xy only) nearest to `p` (xy); `p` itself when inside.
// One point is a point, two a segment.
Vec3 ClosestPointInHull(std::span<const Vec3> points, const Vec3& p);

}  // namespace tandem::control
