// The protective fall controller (second paper, §1 and §2.6: "a character falling down will
// automatically put its hands down to cushion the impact"). It bids while the character is falling
// (controllers/balance.h) and, while active, lets the body fall under physics (y = 0: no Cartesian
// servo, no invisible support) with the joints tracking a pose made from the body's own: the arms
// reach toward the ground where the fall is headed (each hand a shoulder's width to its side of the
// point ahead of the capture point), the head held on the trunk's line, chin in, so it stays off
// the ground; the rest of the body keeps its pose, damped. It succeeds once the character has
// lain at rest for `rest_time`, for a get-up controller to take it from there.
#pragma once

#include <string>

#include "tandem/controllers/controller.h"

namespace tandem::controllers {

struct ProtectiveSpec {
  control::KdParams kd;        // the joint tracker's settings; y is fixed at 0
  double rest_time = 0.5;      // [s] at rest this long: succeeded
  double reach_ahead = 0.3;    // [m] how far ahead of the capture point the hands aim
  double head_flexion = 0.35;  // [rad] chin in: the head turned forward about the neck
  // false: the same fall with no protective reflex (arms and head keep their pose): the
  // comparison the issue asks for
  bool reach = true;
};

class ProtectiveController final : public Controller {
 public:
  ProtectiveController(std::string name, const anim::BodyModel& body, ProtectiveSpec spec);

  const std::string& name() const override { return name_; }
  ControlMode mode() const override { return ControlMode::kDynamic; }
  // Bids 0 (takes over from anything that asks) while the character falls.
  std::optional<Bid> CanActivate(const CharacterView& view) const override;
  void Activate(const CharacterView& view, const Bid& bid) override;
  void Target(const CharacterView& view, physics::KinematicState& out) override;
  ControllerStatus Status(const CharacterView& view) const override;
  const control::KdParams* kd() const override { return &spec_.kd; }

 private:
  std::string name_;
  const anim::BodyModel* body_;
  ProtectiveSpec spec_;
  Vec3 fall_direction_ = Vec3::UnitX();
  double rest_since_ = 0;  // [s] simulation time since which it has lain at rest
  bool rested_ = false;
};

}  // namespace tandem::controllers
