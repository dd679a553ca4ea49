// The character's own motion as a pair of controllers for its supervisor's pool: whatever the
// character would follow without a supervisor (control::Simulation::BaseTarget): its scene
// motion, or the live performer streaming into it under `tandem serve`. So a performer's
// character can be knocked over, protect itself, get up on a get-up clip and be given back to the
// performer, who kept streaming all along.
//
// MotionController (kinematic) plays that motion, placed where the character was when it took
// over: at the start that is where the motion is (identity); after a fall and a get-up elsewhere,
// the motion goes on from where the character stands, turned the way it faces (the performer's
// later movement, not their place, is what the character follows). It bids by Eq. 1 with the
// motion's pose now (a live motion has no other frame to enter at) under its threshold, and not
// for a simulated character that is falling. Its touches and passive ground are a clip
// controller's (controllers/clip_controller.h).
//
// MotionTrackingController (dynamic) follows through: the KD controller follows the same placed
// motion from the switch on, failing when the character falls or is down, succeeding once it has
// followed closely for a while untouched, as a clip's tracking controller does.
//
// Usage:
//   auto motion = std::make_unique<MotionController>("performer", body, spec);
//   auto follow = std::make_unique<MotionTrackingController>("performer.tracking", tracking);
#pragma once

#include <string>
#include <vector>

#include "tandem/controllers/clip_controller.h"
#include "tandem/controllers/controller.h"
#include "tandem/controllers/pose_features.h"

namespace tandem::controllers {

struct MotionControllerSpec {
  ClipControllerSpec clip;  // threshold, contact_threshold, passive
  SimilarityWeights weights = DefaultSimilarityWeights();
};

class MotionController final : public Controller {
 public:
  MotionController(std::string name, const anim::BodyModel& body, MotionControllerSpec spec);

  const std::string& name() const override { return name_; }
  ControlMode mode() const override { return ControlMode::kKinematic; }
  bool follows_motion() const override { return true; }
  std::optional<Bid> CanActivate(const CharacterView& view) const override;
  void Activate(const CharacterView& view, const Bid& bid) override;
  void Activate(const CharacterView& view, const Handover& from) override;
  void Target(const CharacterView& view, physics::KinematicState& out) override;
  ControllerStatus Status(const CharacterView&) const override {
    return ControllerStatus::kNominal;  // a motion held at its end, or a performer, goes on
  }
  std::optional<Handover> Playing(double time) const override;
  bool GroundIsPassive(int, const physics::KinematicState&) const override { return true; }
  bool Absorbs(const CharacterView& view) const override;
  std::span<const std::string> passive() const override { return spec_.clip.passive; }

 private:
  // Eq. 1's s between `features` and those of `target`.
  double Similarity(std::span<const double> features, const physics::KinematicState& target) const;

  std::string name_;
  const anim::BodyModel* body_;
  MotionControllerSpec spec_;
  std::vector<double> weights_;                  // (FeatureSize) Eq. 1's per dimension
  Transform placement_ = Transform::Identity();  // the motion's world -> where it plays
  physics::KinematicState last_;                 // the last target, for touches
  mutable std::vector<double> scratch_;          // the target's features
};

class MotionTrackingController final : public Controller {
 public:
  MotionTrackingController(std::string name, TrackingSpec spec);

  const std::string& name() const override { return name_; }
  ControlMode mode() const override { return ControlMode::kDynamic; }
  bool follows_motion() const override { return true; }
  // Only takes over from its kinematic controller (Activate with a Handover): no bid.
  std::optional<Bid> CanActivate(const CharacterView&) const override { return std::nullopt; }
  void Activate(const CharacterView& view, const Bid& bid) override;
  void Activate(const CharacterView& view, const Handover& from) override;
  void Target(const CharacterView& view, physics::KinematicState& out) override;
  ControllerStatus Status(const CharacterView& view) const override;
  std::optional<Handover> Playing(double time) const override;
  const control::KdParams* kd() const override { return &spec_.kd; }

 private:
  std::string name_;
  TrackingSpec spec_;
  Transform placement_ = Transform::Identity();
  Settling settling_;
};

}  // namespace tandem::controllers
