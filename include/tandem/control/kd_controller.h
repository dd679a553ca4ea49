// The KD controller of one character (section 4): every step, each body gets the Cartesian servo
// f_K of Eq. 5 (and our orientation servo) scaled by its KD weight y, and each joint the tracker
// torque of Eq. 7; y comes from the support rule y = alpha^k of Eq. 8, a fixed value, or
// per-body overrides. y = 1 everywhere behaves kinematically, y = 0 is physics with joint
// tracking only.
//
// Usage:
//   KdController kd(body_model, params);
//   each step: kd.Apply(world, c, target, contacts);  world.Step();
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/control/cartesian_servo.h"
#include "tandem/control/joint_tracker.h"
#include "tandem/control/support.h"
#include "tandem/physics/world.h"

namespace tandem::control {

enum class TrackerKind { kPd, kStablePd };

struct KdParams {
  ServoTuning servo;                          // per-body gains from the body's mass and inertia
  std::optional<double> k_p, d_p, max_force;  // overrides of the tuned linear servo gains
  std::optional<double> saturation_s;         // s of Eq. 6 for the kPaper form [1/m]
  JointTrackerParams tracker;                 // scaled per joint by its strength
  TrackerKind tracker_kind = TrackerKind::kPd;
  double strength_scale = 1.0;  // multiplies every joint's strength
  SupportRuleParams support;
  std::optional<double> fixed_y;    // set: y for every body, the support rule is off
  std::vector<double> y_overrides;  // empty or (nbodies): NaN = rule, else fixed y
};

class KdController {
 public:
  KdController(const anim::BodyModel& model, const KdParams& params);

  // Computes and applies the loads for one step of `character` towards `target` (body frames
  // and frame-origin velocities, world). `contacts` is the world's contact list of this step.
  void Apply(physics::World& world, int character, const physics::KinematicState& target,
             std::span<const physics::Contact> contacts);

  // The KD weights of the last Apply (nbodies).
  std::span<const double> y() const { return y_; }
  // Which bodies touched the ground (or a static object) at the last Apply (nbodies).
  std::span<const bool> supports() const { return {supports_.get(), y_.size()}; }
  const KdParams& params() const { return params_; }

 private:
  const anim::BodyModel* model_;
  KdParams params_;
  std::vector<int> parents_;
  std::vector<CartesianServoParams> servo_;  // (nbodies)
  std::vector<JointTrackerParams> tracker_;  // (nbodies)
  std::vector<double> strength_;             // (nbodies) [N m]
  SupportWeightFilter filter_;
  std::vector<double> y_;
  std::vector<double> y_target_;
  std::unique_ptr<bool[]> supports_;  // (nbodies); bool[] because spans of bool need one
};

}  // namespace tandem::control
