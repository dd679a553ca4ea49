// Pose repair by inverse kinematics: damped least squares with a pull toward the input pose and
// a per-joint limit on how far it may turn (paper 1, section 3: "an optimization for the pose
// that satisfies the environment constraints ... and the joint limits while minimizing the
// difference from the interpolated pose q^").
//
// Each iteration takes, over small world-frame rotations dtheta_j of the joints that may move
// (the chain_length joints above each target's joint), the damped least-squares step
//   dtheta = J+ e - pull (I - J+ J) d,   J+ = J^T (J J^T + lambda^2 I)^-1
// with e the targets' position errors, J = d p / d theta (J_j = -[p - p_j]x for a joint at p_j),
// lambda the damping (Buss and Kim, "Selectively damped least squares for inverse kinematics",
// 2005, section 3), and d the joints' deviation from q^ (rotation vectors), removed inside J's
// null space so that staying close to q^ does not fight the targets. After each step a joint
// turned further than max_deviation from its q^ rotation is slerped back to that limit. Root
// translation and the joints outside the chains are untouched. With `limits`, a joint is then
// also slerped back into its anatomical range (the body model's, control/ls_policy.h), and a
// hinge's Jacobian columns keep only the turn about its axis, so the solver searches the poses
// a simulated knee or elbow can take instead of projecting onto them afterwards.
#pragma once

#include <span>

#include "tandem/anim/motion.h"
#include "tandem/anim/skeleton.h"
#include "tandem/core/math.h"

namespace tandem::anim {

// A point constraint: the origin of `joint` at `position_w` [m], world frame.
struct IkTarget {
  int joint = -1;
  Vec3 position_w = Vec3::Zero();
  int chain_length = 0;  // >= 0: joints above `joint` that may turn for it; 0: the options'
};

// A joint's anatomical range: its local rotation stays within max_angle of reference_l.
struct IkJointLimit {
  Quat reference_l = Quat::Identity();  // e.g. the body model's reference (standing) rotation
  double max_angle = kPi;               // [rad] (0, pi]; pi: unlimited
  // a hinge (a simulated knee or elbow): only the turn about hinge_axis (joint frame, from
  // reference_l) is kept, within [hinge_min, hinge_max], as the simulated joint can follow no other
  bool hinge = false;
  Vec3 hinge_axis = Vec3::UnitX();
  double hinge_min = -kPi;  // [rad]
  double hinge_max = kPi;   // [rad]
};

struct IkOptions {
  int chain_length = 4;        // >= 1: joints above each target's joint that may turn
  int max_iterations = 30;     // >= 1
  double tolerance = 1e-4;     // [m] stop when every target is this close
  double damping = 0.05;       // [m] lambda, > 0: bounds the step near singular poses
  double pull = 0.5;           // [0, 1]: share of the deviation from q^ undone per iteration
                               // in the null space (0: plain DLS)
  double max_deviation = kPi;  // [rad] (0, pi]: largest turn of a joint away from q^
  double max_pull_step = kPi;  // [rad] > 0: largest turn of a joint toward q^ per iteration
  // empty, or (njoints): each moving joint is also kept within its range after every step
  std::span<const IkJointLimit> limits = {};

  [[nodiscard]] bool Validate() const;
};

struct IkResult {
  Pose pose;             // the repaired pose
  double max_error = 0;  // [m] largest target distance after the last iteration
  int iterations = 0;    // iterations used
};

// Repairs q_hat (a pose of `skeleton`) to meet the targets. Targets' joints must be in range.
// The iterations start from `initial` when given (a pose of the same skeleton near the answer:
// DLS is local, and an arm hanging down has to turn through a singular pose to reach straight
// up); the pull and max_deviation still measure from q_hat.
IkResult SolveIk(const Skeleton& skeleton, const Pose& q_hat, std::span<const IkTarget> targets,
                 const IkOptions& options = {}, const Pose* initial = nullptr);

// A two-bone solve (hip, knee, ankle; shoulder, elbow, wrist) in world coordinates: the turn of
// the lower bone about `knee_axis` at the knee that makes the hip-ankle distance reach `goal`'s
// (the smaller of the two such turns, so the knee stays bent the way it was; clamped at full
// stretch), then the turn of both bones about the hip that points them at `goal`. Apply `knee`
// about the knee point to the lower bone first, then `hip` about the hip point to both.
struct TwoBoneTurns {
  Quat knee = Quat::Identity();
  Quat hip = Quat::Identity();
};
TwoBoneTurns SolveTwoBone(const Vec3& hip, const Vec3& knee, const Vec3& ankle,
                          const Vec3& knee_axis, const Vec3& goal);

}  // namespace tandem::anim
