// The balance / stand controller (the "KD with the support rule on a standing pose"): a
// dynamic controller that holds the stance the character has when it takes over, its pelvis put
// over the middle of its feet, under the support rule (the pelvis servo only while the feet bear
// it, through them), so a character no clip can take back stands balanced instead of being left
// to fall or to a controller that cannot settle. It bids `score` for a simulated character that is
// up (pelvis at 80 % of its standing height or more) and not falling: a fallback, on Eq. 1's scale
// so that a clip's bid under it wins. It succeeds once the centre of mass has been still (under
// 0.1 m/s) for `settle_time`, untouched; it fails when the character falls.
#pragma once

#include <string>

#include "tandem/controllers/controller.h"

namespace tandem::controllers {

struct StandSpec {
  control::KdParams kd;      // fixed_y is cleared: the support rule decides y
  double score = 0.5;        // [rad] its bid
  double settle_time = 1.0;  // [s]
};

class StandController final : public Controller {
 public:
  StandController(std::string name, const anim::BodyModel& body, StandSpec spec);

  const std::string& name() const override { return name_; }
  ControlMode mode() const override { return ControlMode::kDynamic; }
  std::optional<Bid> CanActivate(const CharacterView& view) const override;
  void Activate(const CharacterView& view, const Bid& bid) override;
  void Target(const CharacterView& view, physics::KinematicState& out) override;
  ControllerStatus Status(const CharacterView& view) const override;
  const control::KdParams* kd() const override { return &spec_.kd; }

 private:
  std::string name_;
  const anim::BodyModel* body_;
  StandSpec spec_;
  physics::KinematicState stance_;  // the target: the pose at activation, still
  double still_since_ = 0;          // [s]
  bool settled_ = false;
};

}  // namespace tandem::controllers
