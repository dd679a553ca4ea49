// Finite-difference joint velocities of a motion.
//
// Central differences inside the clip, one-sided at its two ends. Angular velocity comes from
// the quaternion logarithm: omega = log(q(t+h) q(t-h)^-1) * 2 / (2h) for world rotations (the
// rotation vector of the relative rotation divided by the time between the frames).
#pragma once

#include <vector>

#include "tandem/anim/motion.h"

namespace tandem::anim {

struct MotionVelocities {
  int num_frames = 0;
  int num_joints = 0;
  std::vector<Vec3> linear_w;   // (num_frames x njoints) [m/s] joint origin velocity, world
  std::vector<Vec3> angular_w;  // (num_frames x njoints) [rad/s] joint angular velocity, world
  std::vector<Vec3> angular_l;  // (num_frames x njoints) [rad/s] relative to the parent, in the
                                // parent frame (the root's is relative to the world)
};

// Velocities of every joint in every frame. A one-frame motion has zero velocities.
MotionVelocities ComputeVelocities(const Motion& motion);

}  // namespace tandem::anim
