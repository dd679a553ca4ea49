// The root heading frame: position on the ground and yaw only.
//
// Features that must not depend on where a character stands or which way it faces (recognition,
// motion matching) are expressed in this frame.
#pragma once

#include "tandem/core/math.h"

namespace tandem::anim {

// Yaw [rad] about world Z of a rotation: the angle of its twist about Z (swing-twist
// decomposition). Zero for a rotation that is a pure half turn about a horizontal axis.
double HeadingAngle(const Quat& rotation_w);

// The heading frame of a root transform: rotation by HeadingAngle about Z, translation the root
// position projected on the ground plane (z = 0).
Transform HeadingFrame(const Transform& root_w);

}  // namespace tandem::anim
