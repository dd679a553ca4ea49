// What the protective and the reflex controllers share to move the arms (internal to the module).
#pragma once

#include "tandem/anim/body_model.h"
#include "tandem/core/math.h"

namespace tandem::controllers::internal {

// A body's long axis in its own frame (its capsule's), Z for a body without one.
inline Vec3 AxisOf(const anim::Body& b) {
  const Vec3 along = b.capsule_to - b.capsule_from;
  return along.norm() > 1e-9 ? Vec3(along.normalized()) : Vec3::UnitZ();
}

// The arms as chains of segments, shoulder to hand; `sign` is +1 for the left (+y in the
// character's frame), -1 for the right.
struct ArmChain {
  anim::Segment upper, fore, hand;
  double sign;
};
inline constexpr ArmChain kArms[] = {
    {anim::Segment::kUpperArmLeft, anim::Segment::kForearmLeft, anim::Segment::kHandLeft, 1.0},
    {anim::Segment::kUpperArmRight, anim::Segment::kForearmRight, anim::Segment::kHandRight, -1.0}};

}  // namespace tandem::controllers::internal
