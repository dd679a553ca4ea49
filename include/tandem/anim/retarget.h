// Retargeting through the body model: a motion of one skeleton replayed on another, segment by
// segment, so an example captured on one rig (a CMU dangle on the iClone skeleton) can be
// composed with a performer on another (issue 5's LS scenario).
//
// Both skeletons are reduced to the same 16 segments (anim/body_model.h). Each target segment's
// joint is turned, parents first, so that its axis (the capsule axis of the body model: along a
// limb, up the trunk, across the hips) points where the source segment's axis points in the
// world; the pelvis and the thorax are also turned about that axis to match the source's spine
// and shoulder lines, which fixes the heading. Limbs keep the twist they inherit (one direction
// does not tell the twist). The pelvis is placed at the source's pelvis height scaled by the two
// legs' length ratio. Joints merged into a body keep the target reference's local rotations.
//
// Works across rest poses (T-pose, A-pose, arms down) because it compares directions in the
// world, not rotations from a rest pose.
#pragma once

#include "tandem/anim/body_model.h"
#include "tandem/anim/motion.h"
#include "tandem/anim/skeleton.h"

namespace tandem::anim {

// `source` is a motion of the skeleton `source_body` was built from; `target_reference` a pose
// of `target_skeleton` (the merged joints' rotations and bone offsets come from it), which
// `target_body` was built from. The result has the target skeleton and the source's frame rate.
Motion RetargetMotion(const Motion& source, const BodyModel& source_body,
                      const Skeleton& target_skeleton, const BodyModel& target_body,
                      const Pose& target_reference);

// One frame of the same (`source_w` is the source's joint world transforms).
Pose RetargetPose(std::span<const Transform> source_w, const BodyModel& source_body,
                  const Skeleton& target_skeleton, const BodyModel& target_body,
                  const Pose& target_reference);

}  // namespace tandem::anim
