#include "tandem/controllers/protective.h"

#include <algorithm>

#include "arms.h"

namespace tandem::controllers {

ProtectiveController::ProtectiveController(std::string name, const anim::BodyModel& body,
                                           ProtectiveSpec spec)
    : name_(std::move(name)), body_(&body), spec_(std::move(spec)) {
  spec_.kd.fixed_y = 0.0;
}

std::optional<Bid> ProtectiveController::CanActivate(const CharacterView& view) const {
  // a kinematic character goes where its clip takes it: only a simulated one falls
  if (!view.dynamic || !view.balance.falling) return std::nullopt;
  return Bid{.score = 0};
}

void ProtectiveController::Activate(const CharacterView& view, const Bid&) {
  fall_direction_ = view.balance.fall_direction;
  rest_since_ = view.time;
  rested_ = false;
}

void ProtectiveController::Target(const CharacterView& view, physics::KinematicState& out) {
  const anim::BodyModel& body = *body_;
  const physics::KinematicState& now = view.state->bodies;
  out.bodies_w = now.bodies_w;
  const int n = body.num_bodies();
  out.linear_velocities_w.assign(n, Vec3::Zero());
  out.angular_velocities_w.assign(n, Vec3::Zero());
  out.com_accelerations_w.clear();
  out.angular_accelerations_w.clear();
  if (view.balance.falling) fall_direction_ = view.balance.fall_direction;
  const Vec3 side = Vec3::UnitZ().cross(fall_direction_);
  const Vec3 ahead = view.balance.capture_point + spec_.reach_ahead * fall_direction_;
  const auto at = [&](anim::Segment s) { return body.segment_to_body[static_cast<int>(s)]; };
  // each body of the chain set to its parent's target and the state's joint offset
  const auto follow_parent = [&](int b) {
    const int p = body.bodies[b].parent;
    const Transform local = now.bodies_w[p].Inverse() * now.bodies_w[b];
    out.bodies_w[b].translation = out.bodies_w[p].Apply(local.translation);
  };
  using anim::Segment;
  for (const internal::ArmChain& arm : internal::kArms) {
    if (!spec_.reach) break;
    const int upper = at(arm.upper);
    if (upper < 0) continue;
    const Vec3 shoulder = now.bodies_w[upper].translation;
    // a hand a shoulder's width to its side of the point ahead, on the ground
    const Vec3 width = shoulder - now.bodies_w[at(Segment::kThorax)].translation;
    Vec3 aim = ahead + arm.sign * side * std::max(0.15, std::abs(width.dot(side)));
    aim.z() = 0;
    Vec3 reach = aim - shoulder;
    if (reach.norm() < 1e-6) continue;
    reach.normalize();
    for (Segment s : {arm.upper, arm.fore, arm.hand}) {
      const int b = at(s);
      if (b < 0) continue;
      if (s != arm.upper) follow_parent(b);
      const Vec3 axis = now.bodies_w[b].rotation * internal::AxisOf(body.bodies[b]);
      out.bodies_w[b].rotation =
          (Quat::FromTwoVectors(axis, reach) * now.bodies_w[b].rotation).normalized();
    }
  }
  // the head on the trunk's line, turned forward (chin in) about the trunk's side axis
  const int head = at(Segment::kHead);
  const int parent = head >= 0 ? body.bodies[head].parent : -1;
  if (spec_.reach && head >= 0 && parent >= 0) {
    const Quat neutral = out.bodies_w[parent].rotation * body.bodies[head].rotation_in_parent;
    const Vec3 trunk_up = out.bodies_w[parent].rotation * internal::AxisOf(body.bodies[parent]);
    const Vec3 forward = trunk_up.cross(side).norm() > 1e-6
                             ? Vec3(side.cross(trunk_up).normalized())
                             : fall_direction_;
    const Vec3 nod = trunk_up.cross(forward);
    const Quat chin_in = nod.norm() > 1e-6
                             ? Quat(Eigen::AngleAxisd(spec_.head_flexion, nod.normalized()))
                             : Quat::Identity();
    out.bodies_w[head].rotation = (chin_in * neutral).normalized();
    follow_parent(head);
  }
  const bool rest = view.balance.at_rest;
  if (!rest) rest_since_ = view.time;
  rested_ = rest && view.time - rest_since_ >= spec_.rest_time;
}

ControllerStatus ProtectiveController::Status(const CharacterView&) const {
  return rested_ ? ControllerStatus::kSucceeded : ControllerStatus::kNominal;
}

}  // namespace tandem::controllers
