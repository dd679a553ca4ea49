#include "tandem/controllers/reflex.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "arms.h"

namespace tandem::controllers {
namespace {

constexpr int kPathSamples = 30;  // along the horizon
// [s] the arms stay up this long after the last threat, then go back to the follow-through's
// target for the rest of settle_time
constexpr double kGuardHold = 0.25;
constexpr double kGuardHalfWidth = 0.04;  // [m] each hand's aim off the object's line

}  // namespace

ReflexController::ReflexController(std::string name, const anim::BodyModel& body, ReflexSpec spec)
    : name_(std::move(name)), body_(&body), spec_(std::move(spec)) {}

std::optional<ReflexController::Threat> ReflexController::Watch(const CharacterView& view) const {
  const int head = body_->segment_to_body[static_cast<int>(anim::Segment::kHead)];
  if (head < 0 || !view.state) return std::nullopt;
  const Vec3 head_at = view.state->com_positions_w[head];
  const Vec3 head_velocity = view.state->bodies.linear_velocities_w[head];
  const Vec3 gravity(0, 0, -spec_.gravity);
  std::optional<Threat> out;
  for (const ObjectView& o : view.objects) {
    const Vec3 relative = o.velocity - head_velocity;
    if (o.velocity.norm() < spec_.min_speed || (o.position - head_at).dot(relative) >= 0) {
      continue;  // slow, or not closing in
    }
    double best = std::numeric_limits<double>::infinity(), best_t = 0;
    Vec3 best_at = o.position;
    for (int k = 0; k <= kPathSamples; ++k) {
      const double t = spec_.horizon * k / kPathSamples;
      const Vec3 p = o.position + o.velocity * t + 0.5 * gravity * t * t;
      const double d = (p - (head_at + head_velocity * t)).norm() - o.radius;
      if (d < best) {
        best = d;
        best_t = t;
        best_at = p;
      }
    }
    if (best <= spec_.margin && (!out || best_t < out->time)) {
      // where it comes from at the head: against its velocity there, relative to the head's
      const Vec3 arriving = o.velocity + gravity * best_t - head_velocity;
      out = Threat{.object = o.index,
                   .time = best_t,
                   .at = best_at,
                   .from = arriving.norm() > 1e-6 ? Vec3(-arriving.normalized()) : Vec3::UnitX()};
    }
  }
  return out;
}

void ReflexController::Guard(const Threat& threat, const Vec3& head_at) {
  // the hands where the object will be just before it is nearest: on its path, guard_distance
  // back along it from there
  guard_toward_ = threat.from;
  guard_offset_ = threat.at + spec_.guard_distance * threat.from - head_at;
}

std::optional<Bid> ReflexController::CanActivate(const CharacterView& view) const {
  if (view.fallen || (view.dynamic && view.balance.falling)) return std::nullopt;
  const std::optional<Threat> threat = Watch(view);
  if (!threat) return std::nullopt;
  return Bid{.score = threat->time};
}

void ReflexController::Activate(const CharacterView& view, const Bid&) {
  // where the arms go comes from the threat Target sees, this step on
  clear_since_ = view.time;
}

void ReflexController::Target(const CharacterView& view, physics::KinematicState& out) {
  const anim::BodyModel& body = *body_;
  const physics::KinematicState& now = view.state->bodies;
  if (under_) {
    under_->Target(view, out);
  } else {
    out.bodies_w = now.bodies_w;
    out.linear_velocities_w.assign(body.num_bodies(), Vec3::Zero());
    out.angular_velocities_w.assign(body.num_bodies(), Vec3::Zero());
    out.com_accelerations_w.clear();
    out.angular_accelerations_w.clear();
  }
  const auto at = [&](anim::Segment s) { return body.segment_to_body[static_cast<int>(s)]; };
  const int head = at(anim::Segment::kHead);
  if (head < 0) return;
  const Vec3 head_at = view.state->com_positions_w[head];
  if (const std::optional<Threat> threat = Watch(view)) {
    Guard(*threat, head_at);
    clear_since_ = view.time;
  }
  if (view.time - clear_since_ >= kGuardHold) return;  // nothing coming: the arms go back
  // both hands between the head and the object, side by side across its line
  Vec3 side = Vec3::UnitZ().cross(guard_toward_);
  side = side.norm() > 1e-6 ? Vec3(side.normalized()) : Vec3::UnitY();
  const Vec3 guard = head_at + guard_offset_;
  using anim::Segment;
  for (const internal::ArmChain& arm : internal::kArms) {
    const int chain[] = {at(arm.upper), at(arm.fore), at(arm.hand)};
    if (chain[0] < 0) continue;
    // which side is this arm's: its shoulder's side of the trunk
    const int thorax = at(Segment::kThorax);
    const Vec3 shoulder = out.bodies_w[chain[0]].translation;
    const double own_side =
        thorax >= 0 ? (shoulder - out.bodies_w[thorax].translation).dot(side) : arm.sign;
    const Vec3 aim = guard + (own_side >= 0 ? 1.0 : -1.0) * kGuardHalfWidth * side;
    Vec3 reach = aim - shoulder;
    if (reach.norm() < 1e-6) continue;
    reach.normalize();
    // each body of the chain turned onto the reach, the next one placed at its joint on it
    Transform parent_before = out.bodies_w[chain[0]];
    for (int i = 0; i < 3; ++i) {
      const int b = chain[i];
      if (b < 0) break;
      const Transform before = out.bodies_w[b];
      if (i > 0) {
        const Transform local = parent_before.Inverse() * before;
        out.bodies_w[b].translation = out.bodies_w[chain[i - 1]].Apply(local.translation);
      }
      const Vec3 axis = before.rotation * internal::AxisOf(body.bodies[b]);
      out.bodies_w[b].rotation = (Quat::FromTwoVectors(axis, reach) * before.rotation).normalized();
      out.linear_velocities_w[b].setZero();
      out.angular_velocities_w[b].setZero();
      parent_before = before;
    }
  }
}

ControllerStatus ReflexController::Status(const CharacterView& view) const {
  if (view.fallen || view.balance.falling) return ControllerStatus::kFailed;
  return view.time - clear_since_ >= spec_.settle_time ? ControllerStatus::kSucceeded
                                                       : ControllerStatus::kNominal;
}

std::optional<Handover> ReflexController::Playing(double time) const {
  return under_ ? under_->Playing(time) : std::nullopt;
}

}  // namespace tandem::controllers
