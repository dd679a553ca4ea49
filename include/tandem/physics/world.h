// The physics world: characters, objects and a ground plane, simulated by MuJoCo.
//
// physics is the only module that sees MuJoCo; this header does not include it. A character is
// an anim::BodyModel turned into MuJoCo bodies (capsules, a free root, ball joints and hinge knees
// and elbows with ranges); its state goes in and out as body transforms and velocities, so a
// kinematic pose hands over to simulation with its momentum. The world steps at a fixed timestep
// (default 1 ms) independent of any motion's frame rate.
//
// Usage:
//   auto world = physics::World::Create(spec);         // Result<World>
//   world->SetCharacterState(0, kinematic_state);      // e.g. sampled from a capture
//   for (...) { world->ApplyBodyForce(0, b, f); world->Step(); }
//   const auto state = world->GetCharacterState(0);
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/anim/motion.h"
#include "tandem/core/error.h"
#include "tandem/core/math.h"

namespace tandem::physics {

struct CharacterSpec {
  std::string name;  // unique in the world; MuJoCo names are prefixed "name/"
  anim::BodyModel body;
  double joint_damping = 1.0;    // [N m s/rad] passive damping at every joint
  double joint_armature = 0.01;  // [kg m^2] added rotor inertia, keeps light hands stable at 1 ms
  double friction = 1.0;         // sliding friction coefficient of the character's geoms
  // Collisions between a character's own bodies. Off by default: capsules are coarser than a
  // body, so captured poses interpenetrate (a hand brushing the hip, thighs at the belly) and
  // would be pushed apart by forces no performer felt. Other characters, objects and the
  // ground always collide.
  bool self_collision = false;
};

enum class Shape { kSphere, kBox, kCapsule };

// A scripted launch: at `time`, the object is placed at `position` moving at `velocity`.
struct Launch {
  double time = 0;               // [s] world time
  Vec3 position = Vec3::Zero();  // [m] world
  Vec3 velocity = Vec3::Zero();  // [m/s] world
};

struct ObjectSpec {
  std::string name;  // unique among objects
  Shape shape = Shape::kSphere;
  // [m] sphere: (radius); box: (half x, half y, half z); capsule: (radius, half length), along z
  Vec3 size = Vec3(0.1, 0, 0);
  double mass = 1.0;             // [kg] for dynamic objects, > 0
  bool dynamic = true;           // false: fixed in the world (a bar, a wall)
  Transform pose;                // [m] initial pose in the world
  Vec3 velocity = Vec3::Zero();  // [m/s] initial linear velocity
  double friction = 0.8;
  std::vector<Launch> launches;  // applied when the world time reaches each
};

// A hand (or any body) holding on to a point fixed in the world: a bar, a ledge, a rope's end. A
// ball-joint constraint (MuJoCo's `connect` equality) keeps the body's point `anchor_l` on
// `target_w`, carrying the body's weight, and lets it turn freely about that point, as a grip
// on a bar turns. It can be let go of and taken again while the world runs (World::SetGrip).
struct GripSpec {
  int character = 0;
  int body = 0;                  // the gripping body (e.g. a hand) of that character
  Vec3 anchor_l = Vec3::Zero();  // [m] the point that holds on, in the body's frame
  Vec3 target_w = Vec3::Zero();  // [m] where it holds on, in the world
  bool active = true;            // holding at the start
  double time_constant = 0.005;  // [s] of the constraint's correction, >= 2 timesteps
};

struct WorldSpec {
  double timestep = 0.001;           // [s] physics step, > 0
  Vec3 gravity = Vec3(0, 0, -9.81);  // [m/s^2]
  double ground_friction = 1.0;      // sliding friction of the ground plane
  // [m] >= 0 contacts with the ground act this far from it (MuJoCo's geom margin): a foot's box
  // resting on the floor keeps its four corners' contacts from step to step instead of one to
  // four of them coming and going, so the load it bears does not jump. It stands that much above
  // the floor, a few millimetres.
  double contact_margin = 0.003;
  std::vector<CharacterSpec> characters;
  std::vector<ObjectSpec> objects;
  std::vector<GripSpec> grips;
};

// Bodies' motion as the body model sees it: per body, the world transform of its frame and the
// velocity of its frame origin. (nbodies) each.
struct KinematicState {
  std::vector<Transform> bodies_w;
  std::vector<Vec3> linear_velocities_w;   // [m/s]
  std::vector<Vec3> angular_velocities_w;  // [rad/s]
  // optional, empty or (nbodies): what a controller may feed forward
  std::vector<Vec3> com_accelerations_w;      // [m/s^2] of each body's centre of mass
  std::vector<Vec3> angular_accelerations_w;  // [rad/s^2]
};

struct CharacterState {
  KinematicState bodies;
  std::vector<Vec3> com_positions_w;     // (nbodies) [m] each body's centre of mass
  Vec3 com = Vec3::Zero();               // [m] whole-body centre of mass
  Vec3 linear_momentum = Vec3::Zero();   // [kg m/s]
  Vec3 angular_momentum = Vec3::Zero();  // [kg m^2/s] about the centre of mass
  double kinetic_energy = 0;             // [J]
};

// Joint coordinates of one character, per body (index 0 is the free root and holds nothing).
struct JointState {
  std::vector<Quat> rotations;       // (nbodies) rotation relative to the parent body
  std::vector<Vec3> velocities;      // (nbodies) [rad/s] relative angular velocity, child frame
  std::vector<double> hinge_angles;  // (nbodies) [rad] for hinges, 0 elsewhere
};

// One side of a contact.
struct ContactSide {
  enum class Kind { kGround, kCharacter, kObject } kind = Kind::kGround;
  int index = -1;  // character or object index
  int body = -1;   // body index within the character (kCharacter only)
};

struct Contact {
  ContactSide a, b;
  Vec3 position_w = Vec3::Zero();  // [m]
  Vec3 normal_w = Vec3::UnitZ();   // from a to b
  Vec3 force_w = Vec3::Zero();     // [N] force on b (a feels the opposite)
};

struct WorldEvent {
  enum class Kind { kDivergence, kLaunch } kind = Kind::kDivergence;
  double time = 0;  // [s]
  int index = -1;   // character (divergence) or object (launch)
  std::string detail;
};

class World {
 public:
  // Builds the MuJoCo model; fails with the reason if a spec is invalid.
  static Result<World> Create(const WorldSpec& spec);

  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  ~World();

  const WorldSpec& spec() const;
  double time() const;
  int num_characters() const;
  int num_bodies(int character) const;

  // Sets a character's state from body transforms and velocities; joint rotations outside the
  // model's joints (a hinge's off-axis part) are projected. Recomputes positions and contacts.
  void SetCharacterState(int character, const KinematicState& state);
  // State reads are of the integrated state after the last Step (or the last state write); the
  // overloads with an output reuse its storage, for the per-step loop.
  CharacterState GetCharacterState(int character) const;
  void GetCharacterState(int character, CharacterState& out) const;
  // [J] the kinetic energy the character's bodies have moving as `state` says (the sum that
  // CharacterState::kinetic_energy makes of the simulated state), without writing it: of a
  // kinematic target, what the motion itself carries.
  double KineticEnergy(int character, const KinematicState& state) const;
  JointState GetJointState(int character) const;
  void GetJointState(int character, JointState& out) const;
  // GetJointState with the velocities a kinematic character had at the end of the last step's
  // integration, before it was put back on its target: what that step's contacts (a ball, a
  // foot on it) would have done to it, for a supervisor deciding whether a touch matters. Of a
  // dynamic character, its velocities. Here velocities[0] is the root's angular velocity in its
  // own frame.
  void GetStruckJointState(int character, JointState& out) const;
  // The character's joint-space dynamics now: the mass matrix M (nv x nv) and the bias C (nv,
  // Coriolis, centrifugal, gravity and passive) of M q_ddot + C = tau, in the order of its
  // dofs: the free root's 6 (linear world, angular local), then each body's joint (a ball's 3 in
  // the child frame, a hinge's 1), bodies in model order. For stable PD (control/stable_pd.h).
  void GetJointDynamics(int character, Eigen::MatrixXd& mass, Eigen::VectorXd& bias) const;
  // Where a body's joint dofs start in that order.
  int JointDofIndex(int character, int body) const;

  // Kinematic playback: each step ends with the character on its kinematic target (set before
  // the step, for the step's end time); through the step it moves with the target velocities,
  // so other bodies collide with it and are pushed while it is not.
  void SetKinematic(int character, bool kinematic);
  // Gives a kinematic character the velocities the last step's integration left it with before
  // it was put back on its target (GetStruckJointState): what that step's contacts did to it. A
  // kinematic character handed to physics after a touch then carries the touch's impulse, as if
  // it had been dynamic at the step of contact. Does nothing without such a step.
  void KeepStruckVelocities(int character);
  bool kinematic(int character) const;
  void SetKinematicTarget(int character, const KinematicState& target);

  // Loads for the next step only (cleared by Step). Forces act at the body's centre of mass.
  void ApplyBodyForce(int character, int body, const Vec3& force_w);
  void ApplyBodyTorque(int character, int body, const Vec3& torque_w);
  // Torque at the body's joint to its parent, in the body (child) frame; a hinge takes the
  // component along its axis. Not for the root body.
  void ApplyJointTorque(int character, int body, const Vec3& torque_l);

  // One physics step: launches due, the step, then the divergence guard (NaN or speeds over
  // 100 m/s or 200 rad/s put the character back on its kinematic target and record an event).
  void Step();

  // The contacts solved in the last step, with their forces (valid until the next Step).
  std::span<const Contact> Contacts() const;
  // Events since the last call.
  std::vector<WorldEvent> TakeEvents();

  // Puts a dynamic object at `position` [m] moving at `velocity` [m/s] now (records a launch).
  void LaunchObject(int object, const Vec3& position, const Vec3& velocity);

  Transform ObjectPose(int object) const;
  Vec3 ObjectVelocity(int object) const;

  // Grips (WorldSpec::grips): take hold (at `target_w`) or let go, from the next step on.
  void SetGrip(int grip, bool active, const Vec3& target_w);
  void SetGrip(int grip, bool active);
  bool grip_active(int grip) const;
  // [m] where the grip's anchor is now, and how far from its target.
  Vec3 GripPoint(int grip) const;
  double GripError(int grip) const;
  // [N] the force the grip put on its body in the last step (world frame, at the anchor; zero
  // while it does not hold): what the bar carries.
  Vec3 GripForce(int grip) const;

  // The generated MJCF of the whole world.
  const std::string& ModelXml() const;

 private:
  struct Impl;
  explicit World(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// MJCF of one character standing on a ground plane, for `tandem model export` and MuJoCo's own
// viewer (mujoco-simulate).
Result<std::string> CharacterModelXml(const CharacterSpec& character);

}  // namespace tandem::physics

namespace tandem::physics {

// The state moved rigidly by `move`: frames turned and shifted, velocities and accelerations
// turned (a clip placed in the world, a loop cycle carried on).
void MoveKinematicState(const Transform& move, KinematicState& state);
// The state standing still: velocities and accelerations zero (a held last pose).
void StopKinematicState(KinematicState& state);

// The kinematic state of a character's bodies following a motion at time t [s]: body transforms
// from forward kinematics, velocities by central differences over +-h [s] (one-sided at the
// clip's ends), so playback hands over to simulation with its momentum; accelerations by second
// differences over the same samples.
KinematicState SampleKinematicState(const anim::BodyModel& model, const anim::Motion& motion,
                                    double t, double h = 1.0 / 240.0);

// SampleKinematicState at every time step, at the cost of an interpolation: the states at the
// motion's frames are computed once each and blended between the two frames around t (positions,
// velocities and accelerations linearly, rotations by nlerp), with velocities and accelerations
// from differences between frames kStencil apart: one frame at 30 Hz and below, more at higher
// rates (4 at 120 Hz), so that a capture's millimetre jitter, which second differences over one
// 120 Hz frame turn into tens of m/s^2, does not reach the feed-forward. A 1 kHz loop over a
// 120 Hz capture then runs about one forward kinematics pass per 8 steps instead of three per
// step. Keeps the two frames in use and the body transforms of the frames their differences
// need.
//
// Usage:
//   KinematicTrack track;
//   each step: track.Sample(body_model, motion, t, target);
class KinematicTrack {
 public:
  // Writes the state at t [s] (clamped to the clip) into `out`, reusing its storage. `model`
  // and `motion` must be the same on every call.
  void Sample(const anim::BodyModel& model, const anim::Motion& motion, double t,
              KinematicState& out);

 private:
  struct CachedBodies {
    int frame = -1;
    std::vector<Transform> bodies;
  };
  const std::vector<Transform>& FrameBodies(const anim::BodyModel& model,
                                            const anim::Motion& motion, int g);
  void FrameState(const anim::BodyModel& model, const anim::Motion& motion, int f,
                  KinematicState& s);

  int frame_ = -1;  // the frame in before_; after_ holds frame_ + 1
  KinematicState before_, after_;
  std::array<CachedBodies, 16> cache_;  // frames g at slot g % 16
  anim::Pose pose_;                     // scratch for the sampled pose
};

}  // namespace tandem::physics
