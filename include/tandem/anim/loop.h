// A clip that plays over and over the way game engines play root motion: each cycle starts where
// the last one ended, turned as the last one turned, instead of jumping back to the clip's start.
//
// One cycle's displacement is the move of the pelvis's heading frame (anim/heading.h: its ground
// projection and yaw) from the clip's first frame to its last. Cycle k plays the clip moved by
// the displacement k times. Where the last frame and the displaced first frame still differ (the
// pelvis's height and tilt, every joint's rotation: a capture seldom ends in the pose it began
// in), MakeLoopable bends the clip's last `blend` seconds onto the displaced first frame, so the
// seam is continuous in position and nearly so in velocity; the rest of the clip is untouched.
#pragma once

#include "tandem/anim/motion.h"
#include "tandem/core/math.h"

namespace tandem::anim {

// The displacement of one cycle of `motion`: the heading frame of `pelvis_joint` at the last frame
// times the inverse of its heading frame at the first. A rotation about Z and a floor translation.
Transform LoopDisplacement(const Motion& motion, int pelvis_joint);

// Blends the seam of `motion` for looping (see above) over its last `blend` [s] (at most a third
// of the clip), and returns the cycle's displacement (LoopDisplacement before the blend). A motion
// of fewer than three frames is left as it is.
Transform MakeLoopable(Motion& motion, int pelvis_joint, double blend = 0.3);

// `displacement` applied `cycles` times (>= 0).
Transform RepeatDisplacement(const Transform& displacement, int cycles);

}  // namespace tandem::anim
