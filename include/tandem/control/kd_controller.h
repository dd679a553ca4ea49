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

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/control/cartesian_servo.h"
#include "tandem/control/hit_response.h"
#include "tandem/control/joint_tracker.h"
#include "tandem/control/support.h"
#include "tandem/physics/world.h"

namespace tandem::control {

enum class TrackerKind { kPd, kStablePd };

// How the Cartesian servo's gains are chosen per body.
enum class ServoGains {
  kUniform,      // the same gains on every body (the paper's f_K): a supporting foot at y = 1
                 // holds a whole body, which mass-scaled gains cannot
  kPerBodyMass,  // gains for the same response on every body (ServoTuning), for playback-like
                 // tracking where y is high everywhere
};

struct KdParams {
  ServoGains gains = ServoGains::kUniform;
  CartesianServoParams uniform{.k_p = 1.0e4,
                               .d_p = 600.0,
                               .max_force = 3000.0,
                               .k_r = 400.0,
                               .d_r = 20.0,
                               .max_torque = 300.0};
  double timestep = 0.001;  // [s] the physics step, for the stability limits on damping
  // per-body gains from each body's mass and inertia; stiffer than ServoTuning's defaults so that
  // y = 1 tracks captures within centimetres (docs/kd-control.md)
  ServoTuning servo{.frequency = 8.0, .max_acceleration = 200.0};
  std::optional<double> k_p, d_p, max_force;  // overrides of the tuned linear servo gains
  std::optional<double> saturation_s;         // s of Eq. 6 for the kPaper form [1/m]
  JointTrackerParams tracker;                 // scaled per joint by its strength
  TrackerKind tracker_kind = TrackerKind::kPd;
  double strength_scale = 1.0;  // multiplies every joint's strength
  // the support rule; airborne defaults to kFromRoot here: in simulation a walking character
  // loses contact for tens of milliseconds at a time, and kPureDynamic then drops every y to 0
  // and lets it collapse (measured on CMU 07_01 walking at alpha 0.5: 13 cm mean tracking error
  // with kPureDynamic, 2.2 cm with kFromRoot)
  SupportRuleParams support{.airborne = AirborneRule::kFromRoot};
  double support_margin = 0.02;   // [m] a body this close to the ground counts as support
  std::optional<double> fixed_y;  // set: y for every body, the support rule is off
  // Feed-forward (ours, not the paper's): y * (m a_hat - m g) on each body's force and
  // y * I alpha_hat on its torque, the inverse dynamics of the target that the PD servo would
  // otherwise have to build up through error. With it y = 1 follows fast motion (a kick) and has
  // no gravity sag; y < 1 keeps its proportional share, as Eq. 5 does.
  bool feedforward = true;
  std::vector<double> y_overrides;  // empty or (nbodies): NaN = rule, else fixed y
  // a struck body goes limp and recovers (hit_response.h); scales y and the joint torques
  HitResponseParams hit_response;
};

class KdController {
 public:
  KdController(const anim::BodyModel& model, const KdParams& params);

  // Computes and applies the loads for one step of `character` towards `target` (body frames
  // and frame-origin velocities, world). `contacts` is the world's contact list of this step.
  void Apply(physics::World& world, int character, const physics::KinematicState& target,
             std::span<const physics::Contact> contacts);
  // The same with the character's state as the world reports it now (GetCharacterState), for
  // a loop that reads it anyway.
  void Apply(physics::World& world, int character, const physics::CharacterState& state,
             const physics::KinematicState& target, std::span<const physics::Contact> contacts);

  // The KD weights of the last Apply (nbodies), hit response included.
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
  std::vector<double> inertia_;              // (nbodies) [kg m^2] representative moment
  std::vector<double> reach_;  // (nbodies) [m] farthest the body's geometry is from its origin
  SupportRule rule_;
  SupportWeightFilter filter_;
  HitResponse hits_;
  std::vector<double> impulses_;   // (nbodies) [N s] received from hits this step
  physics::CharacterState state_;  // buffers of the per-step state reads
  physics::JointState joints_;
  // stable PD (tracker_kind kStablePd): the joint-space problem of one step
  struct StablePdBuffers {
    Eigen::MatrixXd mass;
    Eigen::VectorXd bias, error, velocity, target_velocity, kp, kd;
  } spd_;
  void ApplyStablePd(physics::World& world, int character);
  std::vector<double> y_;
  std::vector<double> y_target_;
  std::unique_ptr<bool[]> supports_;  // (nbodies); bool[] because spans of bool need one
};

// Whether a contact with `other` supports a body, as the support rule counts supports: the
// ground, or a fixed object of `spec` (standing on a box, hanging from a bar). A dynamic object
// (a thrown ball) or another character is not one.
bool IsSupport(const physics::ContactSide& other, const physics::WorldSpec& spec);

}  // namespace tandem::control
