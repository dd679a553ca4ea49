// How a foot of the body model moves through a capture, from the skeleton alone (no geometry):
// what the floor fit and the sole's placement on the foot both start from.
#pragma once

#include <span>
#include <vector>

#include "tandem/anim/body_model.h"
#include "tandem/anim/skeleton.h"

namespace tandem::anim::internal {

struct FootTrack {
  std::vector<double> lowest;   // (nframes) [m] lowest joint or end site the foot carries
  std::vector<double> speed;    // (nframes) [m/s] of its slowest joint or end site
  std::vector<double> fastest;  // (nframes) [m/s] of its fastest: 0 only where it all rests
};

// `joints_w` is (nframes x njoints), frame-major (ForwardKinematicsClip); speeds are central
// differences at `frame_rate` [Hz], one-sided at the ends. The slowest point is what a rolling
// foot stands on: the heel early in a step, the toes late; the fastest says whether it stands flat.
FootTrack TrackFoot(const Skeleton& skeleton, const Body& foot, std::span<const Transform> joints_w,
                    int num_frames, double frame_rate);

}  // namespace tandem::anim::internal
