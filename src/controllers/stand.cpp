#include "tandem/controllers/stand.h"

namespace tandem::controllers {
namespace {

constexpr double kUpright = 0.8;  // of the standing pelvis height: up
constexpr double kStill = 0.1;    // [m/s] of the centre of mass

}  // namespace

StandController::StandController(std::string name, const anim::BodyModel& body, StandSpec spec)
    : name_(std::move(name)), body_(&body), spec_(std::move(spec)) {
  spec_.kd.fixed_y.reset();
}

std::optional<Bid> StandController::CanActivate(const CharacterView& view) const {
  if (!view.dynamic || view.fallen || view.balance.falling) return std::nullopt;
  if (view.balance.pelvis_height < kUpright * view.standing_height) return std::nullopt;
  return Bid{.score = spec_.score};
}

void StandController::Activate(const CharacterView& view, const Bid&) {
  const anim::BodyModel& body = *body_;
  stance_ = view.state->bodies;
  const int n = body.num_bodies();
  stance_.linear_velocities_w.assign(n, Vec3::Zero());
  stance_.angular_velocities_w.assign(n, Vec3::Zero());
  stance_.com_accelerations_w.clear();
  stance_.angular_accelerations_w.clear();
  // the upper body moved over the middle of the feet (the feet stay where they are)
  const int left = body.segment_to_body[static_cast<int>(anim::Segment::kFootLeft)];
  const int right = body.segment_to_body[static_cast<int>(anim::Segment::kFootRight)];
  if (left >= 0 && right >= 0) {
    Vec3 shift = 0.5 * (stance_.bodies_w[left].translation + stance_.bodies_w[right].translation) -
                 view.state->com;
    shift.z() = 0;
    for (int b = 0; b < n; ++b) {
      const anim::Segment s = body.bodies[b].segment;
      const bool leg = s == anim::Segment::kFootLeft || s == anim::Segment::kFootRight ||
                       s == anim::Segment::kShankLeft || s == anim::Segment::kShankRight;
      if (!leg) stance_.bodies_w[b].translation += shift;
    }
  }
  still_since_ = view.time;
  settled_ = false;
}

void StandController::Target(const CharacterView& view, physics::KinematicState& out) {
  out = stance_;
  const bool still =
      !view.touched && view.state->com.allFinite() &&
      view.state->linear_momentum.norm() < kStill * std::max(1e-9, body_->total_mass);
  if (!still) still_since_ = view.time;
  settled_ = still && view.time - still_since_ >= spec_.settle_time;
}

ControllerStatus StandController::Status(const CharacterView& view) const {
  if (view.fallen || view.balance.falling) return ControllerStatus::kFailed;
  return settled_ ? ControllerStatus::kSucceeded : ControllerStatus::kNominal;
}

}  // namespace tandem::controllers
