// End-effector features for intention recognition (paper section 3: w = [x, v]).
//
// Each frame of a performance or an example clip becomes one feature vector w_t holding, for
// each of five end effectors (head, hands, feet), its position x and velocity v in the root
// heading frame, both divided by the skeleton's standing height so that bodies of other sizes
// match. Alongside it goes D_t, the set of effectors that are unconstrained (not in contact with
// the floor) at that frame: recognition compares only those.
//
// Layout of w_t (kFeatureSize values): for effector e in Effector order, values [6e, 6e + 3) are
// x / H [-] and values [6e + 3, 6e + 6) are v / H * velocity_scale [-].
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include "tandem/anim/contacts.h"
#include "tandem/anim/motion.h"
#include "tandem/core/error.h"

namespace tandem::recognition {

enum class Effector : std::uint8_t { kHead, kHandLeft, kHandRight, kFootLeft, kFootRight };
inline constexpr int kNumEffectors = 5;
inline constexpr int kValuesPerEffector = 6;  // x (3) then v (3)
inline constexpr int kFeatureSize = kNumEffectors * kValuesPerEffector;

// "head", "hand_l", "hand_r", "foot_l", "foot_r".
std::string_view EffectorName(Effector effector);

// A set of effectors: bit e is set if Effector e is in the set.
using EffectorMask = std::uint8_t;
inline constexpr EffectorMask kAllEffectors = (1u << kNumEffectors) - 1;
inline constexpr EffectorMask MaskOf(Effector e) {
  return static_cast<EffectorMask>(1u << static_cast<int>(e));
}
inline constexpr int kNumMasks = 1 << kNumEffectors;

struct FeatureOptions {
  double frame_rate = 30.0;  // [Hz] > 0: clips are resampled to this rate before features
  // [s] > 0: velocities are multiplied by it before they are compared with positions: v * 0.02 s
  // is how far the effector moves in 20 ms. Small, because across styles the same action is
  // performed at other speeds far more than along other paths (docs/recognition.md)
  double velocity_scale = 0.02;
  anim::ContactThresholds contacts;  // for D_t; heights above the estimated floor

  [[nodiscard]] bool Validate() const;
};

// The features of every frame of one clip, at FeatureOptions::frame_rate.
struct FeatureTrack {
  double frame_rate = 30.0;        // [Hz]
  double height = 0;               // [m] H, the standing height the features are divided by
  int num_frames = 0;              //
  std::vector<double> values;      // (num_frames x kFeatureSize) w_t, frame-major
  std::vector<EffectorMask> free;  // (num_frames) D_t: unconstrained effectors
  double start_time = 0;           // [s] time of frame 0 in the source clip

  std::span<const double> frame(int f) const {
    return {values.data() + static_cast<std::size_t>(f) * kFeatureSize, kFeatureSize};
  }
  double duration() const { return num_frames > 1 ? (num_frames - 1) / frame_rate : 0.0; }
};

// Features of a motion. Frames that are a pose pasted in front of the capture (a T-pose, see
// anim::LeadingPoseFrames) are skipped; start_time says where the track starts. Fails, naming
// `source` and the missing part, if the skeleton has no recognisable head, two hands and two
// feet, or the motion is empty.
Result<FeatureTrack> ComputeFeatures(const anim::Motion& motion, const FeatureOptions& options,
                                     std::string_view source);

// The frames [first, last] of a track (clamped to it), as a new track.
FeatureTrack SliceTrack(const FeatureTrack& track, int first, int last);

// The active part of a track: the frames between the first and the last at which the fastest
// effector moves faster than `share` (in (0, 1)) of its peak speed over the track, widened by
// `margin` [s] on each side. It cuts the standing still before and after an action, which would
// otherwise teach the recognizer that standing still is part of every action. Returns the frame
// range as {first, last}.
std::pair<int, int> ActiveRange(const FeatureTrack& track, double share = 0.2, double margin = 0.1);

}  // namespace tandem::recognition
