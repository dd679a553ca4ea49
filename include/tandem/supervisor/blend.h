// The blends of the D→K and K→K transitions (second paper, §2.5 and §2.7): the character's
// state at the switch eased into the new kinematic controller's motion.
//
// The paper blends the current state to the new one over 0.5 s, linearly or by splines. We blend
// the difference: at the switch, the offset of the character's pose from the new target (the
// pelvis's position and rotation in the world, every other body's rotation from its parent) and
// the offset of its velocities; through the blend the offset decays to zero, linearly, or by the
// cubic Hermite spline that starts with the character's own velocity and ends with the target's
// (so nothing jumps at either end). The new motion plays on underneath, and the old one need not
// be kept playing (the same is used for K→K, where the paper cross-fades two playing motions over
// 15 frames at 30 fps: docs/supervisor.md).
#pragma once

#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/core/math.h"
#include "tandem/physics/world.h"

namespace tandem::supervisor {

enum class BlendCurve { kLinear, kSpline };

class PoseBlend {
 public:
  // Starts a blend of `duration` [s] (> 0) from the character's `source` state to `target` (the
  // new controller's target at the same time).
  void Start(const anim::BodyModel& body, const physics::KinematicState& source,
             const physics::KinematicState& target, double duration, BlendCurve curve);
  // Whether a blend runs at `elapsed` [s] since its start.
  bool active(double elapsed) const { return running_ && elapsed < duration_; }
  // The target `target` with the offset at `elapsed` [s] added; velocities by differences with
  // the last output over `dt` [s].
  void Apply(const anim::BodyModel& body, double elapsed, double dt,
             physics::KinematicState& target);
  void Stop() { running_ = false; }

 private:
  bool running_ = false;
  double duration_ = 0.5;
  BlendCurve curve_ = BlendCurve::kSpline;
  Vec3 root_position_ = Vec3::Zero(), root_velocity_ = Vec3::Zero();  // world
  Vec3 root_rotation_ = Vec3::Zero(), root_spin_ = Vec3::Zero();      // world rotation vectors
  std::vector<Vec3> local_rotation_, local_spin_;  // (nbodies) child frame, rotation vectors
  std::vector<Transform> last_;                    // (nbodies) the last output
  std::vector<Transform> scratch_;                 // (nbodies) the output being made
};

}  // namespace tandem::supervisor
