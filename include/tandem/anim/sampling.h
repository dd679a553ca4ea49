// Sampling a motion at any time, resampling to another rate, cutting a time range.
#pragma once

#include "tandem/anim/motion.h"

namespace tandem::anim {

// Pose at time t [s] (clamped to [0, duration]): translations lerped and rotations slerped
// (shortest arc) between the two nearest frames. out is resized to the skeleton.
void SampleMotion(const Motion& motion, double t, Pose& out);
Pose SampleMotion(const Motion& motion, double t);

// The motion resampled at frame_rate [Hz] (> 0) over the same duration; the last new frame is
// at or before the last source frame.
Motion ResampleMotion(const Motion& motion, double frame_rate);

// The frames between start and end [s], both included and clamped to the clip. The first new
// frame is the source's frame at or after start (no resampling; frames are copied as they are).
Motion ExtractRange(const Motion& motion, double start, double end);

}  // namespace tandem::anim
