// The reflex controller (second paper, §2.6: "a dynamic controller that is activated when
// objects are moving towards the character's head will interrupt the kinematic controller to
// prevent injury"). It watches the world's moving objects every arbitration tick, even while
// another controller is nominal (Controller::interrupts), and bids when one is headed for the
// head: its ballistic path (gravity, no drag) passes within `margin` of the head, the head carried
// on at its own velocity, within `horizon`. The score is the time to that closest approach [s]:
// the sooner, the more urgent.
//
// It takes the character into physics over the follow-through of the controller it interrupted
// (Controller::Layer: a clip's tracking controller, which goes on following the clip) and raises
// both arms, straight, toward the point of the object's path `guard_distance` before its closest
// approach, the hands side by side across it: the arms come up before the impact and take it. Once
// nothing has been headed for the head for `settle_time` the arms are back on the follow-through's
// target and it succeeds, for the kinematic controller to bid again (D→K); it fails when the
// character falls, for a protective controller to take it (D→D).
#pragma once

#include <string>

#include "tandem/controllers/controller.h"

namespace tandem::controllers {

struct ReflexSpec {
  double horizon = 0.6;          // [s] how far ahead an object's path is looked at
  double margin = 0.3;           // [m] closest approach of the object's surface to the head
  double min_speed = 2.0;        // [m/s] slower objects are no threat
  double guard_distance = 0.35;  // [m] the hands' aim: this far back along the object's path
  double settle_time = 0.5;      // [s] with no threat this long, it succeeds
  double gravity = 9.81;         // [m/s^2] for the objects' paths
  control::KdParams kd;          // without a follow-through: the KD controller's settings
};

class ReflexController final : public Controller {
 public:
  ReflexController(std::string name, const anim::BodyModel& body, ReflexSpec spec);

  const std::string& name() const override { return name_; }
  ControlMode mode() const override { return ControlMode::kDynamic; }
  bool interrupts() const override { return true; }
  bool layers() const override { return true; }
  void Layer(Controller* under) override { under_ = under; }
  std::optional<Bid> CanActivate(const CharacterView& view) const override;
  void Activate(const CharacterView& view, const Bid& bid) override;
  void Target(const CharacterView& view, physics::KinematicState& out) override;
  ControllerStatus Status(const CharacterView& view) const override;
  std::optional<Handover> Playing(double time) const override;
  const control::KdParams* kd() const override { return under_ ? under_->kd() : &spec_.kd; }

  struct Threat {
    int object = -1;
    double time = 0;            // [s] from now to the closest approach
    Vec3 at = Vec3::Zero();     // [m] the object's centre at the closest approach
    Vec3 from = Vec3::UnitX();  // unit: the direction it comes from there
  };
  // The most urgent object headed for the head in `view`, if any.
  std::optional<Threat> Watch(const CharacterView& view) const;

 private:
  std::string name_;
  const anim::BodyModel* body_;
  ReflexSpec spec_;
  Controller* under_ = nullptr;
  void Guard(const Threat& threat, const Vec3& head_at);

  Vec3 guard_toward_ = Vec3::UnitX();  // unit: where the last threat came from
  Vec3 guard_offset_ = Vec3::Zero();   // [m] where the hands go, from the head
  double clear_since_ = 0;             // [s] since when nothing has been headed for the head
};

}  // namespace tandem::controllers
