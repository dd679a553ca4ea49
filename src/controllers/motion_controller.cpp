#include "tandem/controllers/motion_controller.h"

#include <cmath>

#include "tandem/core/assert.h"

namespace tandem::controllers {
namespace {

const physics::KinematicState& MotionTarget(const CharacterView& view) {
  TANDEM_ASSERT(view.motion_target != nullptr,
                "a motion controller needs the view's motion target (follows_motion)");
  return *view.motion_target;
}

// Where the motion plays when a controller takes over: at the start of the simulation the
// character is on its motion; later, the motion's pelvis heading frame is put on the
// character's (AlignClip), so it goes on from where the character is.
Transform Placement(const CharacterView& view) {
  if (view.time <= 0) return Transform::Identity();
  return AlignClip(MotionTarget(view).bodies_w[0], view.state->bodies.bodies_w[0]);
}

}  // namespace

MotionController::MotionController(std::string name, const anim::BodyModel& body,
                                   MotionControllerSpec spec)
    : name_(std::move(name)),
      body_(&body),
      spec_(std::move(spec)),
      weights_(FeatureWeights(body, spec_.weights)) {}

double MotionController::Similarity(std::span<const double> features,
                                    const physics::KinematicState& target) const {
  scratch_.resize(weights_.size());
  PoseFeatures(*body_, target, scratch_);
  double s = 0;
  for (std::size_t i = 0; i < weights_.size() && i < features.size(); ++i) {
    s += weights_[i] * std::abs(features[i] - scratch_[i]);
  }
  return s;
}

std::optional<Bid> MotionController::CanActivate(const CharacterView& view) const {
  if (view.dynamic && view.balance.falling) return std::nullopt;
  if (!view.motion_target || view.features.empty()) return std::nullopt;
  const double s = Similarity(view.features, *view.motion_target);
  if (!(s <= spec_.clip.threshold)) return std::nullopt;
  return Bid{.score = s};
}

void MotionController::Activate(const CharacterView& view, const Bid&) {
  placement_ = Placement(view);
}

void MotionController::Activate(const CharacterView&, const Handover& from) {
  placement_ = from.placement;
}

void MotionController::Target(const CharacterView& view, physics::KinematicState& out) {
  out = MotionTarget(view);
  physics::MoveKinematicState(placement_, out);
  last_ = out;
}

std::optional<Handover> MotionController::Playing(double time) const {
  return Handover{.clip = 0, .clip_time = time, .placement = placement_, .time = time};
}

bool MotionController::Absorbs(const CharacterView& view) const {
  if (last_.bodies_w.empty() || view.features.empty()) return false;
  return Similarity(view.features, last_) <= spec_.clip.contact_threshold;
}

MotionTrackingController::MotionTrackingController(std::string name, TrackingSpec spec)
    : name_(std::move(name)), spec_(std::move(spec)) {}

void MotionTrackingController::Activate(const CharacterView& view, const Bid&) {
  placement_ = Placement(view);
  settling_.Start(view.time);
}

void MotionTrackingController::Activate(const CharacterView& view, const Handover& from) {
  placement_ = from.placement;
  settling_.Start(view.time);
}

void MotionTrackingController::Target(const CharacterView& view, physics::KinematicState& out) {
  out = MotionTarget(view);
  physics::MoveKinematicState(placement_, out);
  settling_.Update(view, spec_);
}

ControllerStatus MotionTrackingController::Status(const CharacterView& view) const {
  return settling_.Status(view);
}

std::optional<Handover> MotionTrackingController::Playing(double time) const {
  return Handover{.clip = 0, .clip_time = time, .placement = placement_, .time = time};
}

}  // namespace tandem::controllers
