// Pose and Motion: what a skeleton does.
//
// A Pose holds one local transform per joint: a unit rotation and a translation in the parent
// frame. For the root the translation is its world position; for other joints it is the rest
// offset, unless the capture animates that joint's position (some rigs put position channels on
// every joint). A Motion is a skeleton, a frame rate and its frames stored contiguously
// (structure of arrays, frame-major): element (f, j) is at f * njoints + j.
#pragma once

#include <span>
#include <vector>

#include "tandem/anim/skeleton.h"
#include "tandem/core/math.h"
#include "tandem/core/span2d.h"

namespace tandem::anim {

struct Pose {
  std::vector<Vec3> translations;  // (njoints) [m] local translation; [0] is the root position
  std::vector<Quat> rotations;     // (njoints) local rotation in the parent frame

  const Vec3& root_translation() const { return translations[0]; }
  int num_joints() const { return static_cast<int>(rotations.size()); }
};

// The rest pose: identity rotations, rest offsets.
Pose RestPose(const Skeleton& skeleton);

struct Motion {
  Skeleton skeleton;
  double frame_rate = 30.0;        // [Hz] frames per second, > 0
  int num_frames = 0;              // >= 1 for a readable clip
  std::vector<Vec3> translations;  // (num_frames x njoints) [m] local translations
  std::vector<Quat> rotations;     // (num_frames x njoints) local rotations

  int num_joints() const { return skeleton.num_joints(); }
  double frame_time() const { return 1.0 / frame_rate; }
  // [s] time of the last frame; a one-frame motion lasts 0 s.
  double duration() const { return num_frames > 1 ? (num_frames - 1) / frame_rate : 0.0; }

  Span2D<const Vec3> translation_frames() const;
  Span2D<const Quat> rotation_frames() const;
  Span2D<Vec3> translation_frames();
  Span2D<Quat> rotation_frames();

  // Copies one frame out as a Pose.
  Pose frame(int index) const;
  // Appends a pose as a new last frame (sizes must match the skeleton).
  void AppendFrame(const Pose& pose);
};

// Makes a motion of num_frames rest poses.
Motion MakeRestMotion(const Skeleton& skeleton, double frame_rate, int num_frames);

}  // namespace tandem::anim
