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
#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/control/cartesian_servo.h"
#include "tandem/control/hit_response.h"
#include "tandem/control/joint_tracker.h"
#include "tandem/control/support.h"
#include "tandem/control/support_routing.h"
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
  double support_margin = 0.02;  // [m] a body this close to the ground counts as support
  // [s] longest the airborne rule kFromRoot may hold up a character that touches nothing (no
  // contact with the ground or a fixed object, no grip): past it the character is left to physics
  // (every y = 0, as kPureDynamic) until it touches again, so a capture whose support is not in
  // the scene falls instead of floating. Infinity: held for as long as it is airborne. Unset:
  // control::Simulation derives it from the motion's own flight phases (docs/decisions.md).
  std::optional<double> max_unsupported_time;
  std::optional<double> fixed_y;  // set: y for every body, the support rule is off
  // Feed-forward (ours, not the paper's): y * (m a_hat - m g) on each body's force and
  // y * I alpha_hat on its torque, the inverse dynamics of the target that the PD servo would
  // otherwise have to build up through error. With it y = 1 follows fast motion (a kick) and has
  // no gravity sag; y < 1 keeps its proportional share, as Eq. 5 does.
  bool feedforward = true;
  std::vector<double> y_overrides;  // empty or (nbodies): NaN = rule, else fixed y
  // Through the supports (ours; docs/kd-control.md, control/support_routing.h): under the
  // support rule, while the character stands on something (ground, a fixed object, a grip), the
  // servo wrenches are done by its joints and borne by its supports, as far as the contacts can
  // bear them (normal force, friction cone, centre of pressure under the sole); only the rest is
  // applied from outside, at the pelvis, and reported as residual support. The feed-forward is
  // then the target's whole inverse dynamics (every body's m (a - g), not y of it): the joints'
  // work of following the motion. A foot the ground holds has its target where it stands, the
  // leg's targets solved to it. In flight, and under a fixed y, Eq. 5 as written: every wrench
  // from outside on its body. False: Eq. 5 as written always (the paper's invisible support).
  bool through_supports = true;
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
  // What the last Apply held the character with that is neither its joints nor its contacts: the
  // net force [N] of the Cartesian servos and feed-forward on all bodies (world), and their net
  // torque [N m] about the character's centre of mass. The character's momentum changes by
  // gravity, contacts, grips and this.
  const Vec3& residual_force() const { return residual_force_; }
  const Vec3& residual_torque() const { return residual_torque_; }
  // [s] how long the character has touched nothing (no ground or fixed-object contact, no grip),
  // as of the last Apply; 0 while it touches.
  double unsupported_time() const { return unsupported_time_; }
  // Whether the last Apply left the airborne character to physics because it had been unsupported
  // for longer than max_unsupported_time.
  bool released() const { return released_; }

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
  void ApplyServoWrenches(physics::World& world, int character,
                          const physics::CharacterState& state);
  const physics::KinematicState& PlaceFeet(const physics::KinematicState& target,
                                           const physics::CharacterState& state, double dt);
  std::array<Vec3, 2> placement_offset_{Vec3::Zero(), Vec3::Zero()};  // [m] left, right
  std::array<bool, 2> placed_{};
  physics::KinematicState adapted_;  // the target with the held feet where they landed
  SupportRouter router_;
  std::vector<Wrench> wrenches_;             // (nbodies) the servos' of this step
  std::vector<double> load_;                 // (nbodies) [N] its support contacts' normal force
  std::vector<double> load_smoothed_;        // (nbodies) [N] the same low-passed (inf: a grip)
  std::vector<std::vector<Vec3>> points_l_;  // (nbodies) where it last touched, body frame
  std::vector<long> points_step_;            // (nbodies) the step of those points
  long step_ = 0;
  double weight_ = 0;                   // [N] the character's weight
  std::vector<Support> supports_list_;  // scratch of a step
  RoutedWrenches routed_;
  std::vector<double> y_;
  std::vector<double> y_target_;
  Vec3 residual_force_ = Vec3::Zero(), residual_torque_ = Vec3::Zero();
  double unsupported_time_ = 0;
  double landed_time_ = -1;         // [s] since the last landing, negative before the first
  std::vector<Transform> landing_;  // (nbodies) the bodies where it landed
  physics::KinematicState eased_;   // the target easing from them
  const physics::KinematicState& EaseLanding(const physics::KinematicState& target);
  double MeanError(const physics::CharacterState& state,
                   const physics::KinematicState& target) const;
  bool released_ = false;
  std::unique_ptr<bool[]> supports_;  // (nbodies); bool[] because spans of bool need one
};

// Whether a contact with `other` supports a body, as the support rule counts supports: the
// ground, or a fixed object of `spec` (standing on a box, hanging from a bar). A dynamic object
// (a thrown ball) or another character is not one.
bool IsSupport(const physics::ContactSide& other, const physics::WorldSpec& spec);

}  // namespace tandem::control
