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

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include "tandem/anim/body_model.h"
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
  double floor = 0;                // [m] the floor height heights were measured from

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

// One feature frame of a stream: w_t and D_t at a time of the performance.
struct FeatureFrame {
  double time = 0;                          // [s] performance time of this frame
  std::array<double, kFeatureSize> w = {};  // w_t, layout as above
  EffectorMask free = 0;                    // D_t
};

// Features one pose at a time (a live performer, or a scene's performer frame by frame), the
// same per-frame computation as ComputeFeatures so that a recognizer trained on clips sees the
// same numbers online.
//
// What a stream cannot know from one pose, and how it gets it instead:
//   - H is measured from the bone lengths of the `reference` pose given at creation (the same
//     rule as ComputeFeatures, which measures it at the clip's first frame; bone lengths do not
//     depend on the posture, so any pose of the performer's skeleton gives the same H up to
//     how the spine bends between pelvis and neck).
//   - The floor is given (a performer placed in the world stands on z = 0, so scenes and the
//     live server give 0), or, unset, the lowest point of the two feet's geometry in the first
//     pushed pose (the performer is taken to start standing). ComputeFeatures uses the whole
//     clip's estimate (anim::EstimateFloorHeight), which a stream cannot.
//   - Velocities are backward differences at the feature rate, as in ComputeFeatures, except
//     that the first frame has none (zero); ComputeFeatures gives frame 0 frame 1's.
// Poses arrive at any rate: the stream resamples them to FeatureOptions::frame_rate as
// anim::ResampleMotion does (translations lerped, rotations slerped between the two pushed
// poses around each feature time), the first feature frame at the first pose's time; a frame is
// produced once a pose at or after its time has arrived.
//
// Usage:
//   auto stream = FeatureStream::Create(skeleton, reference, options, /*floor=*/0.0, "performer");
//   for each pose: for (const FeatureFrame& f : stream->Push(pose, t)) recognizer.Step(f.w,
//   f.free);
class FeatureStream {
 public:
  // Fails, naming `source`, if the skeleton has no recognisable head, two hands and two feet, or
  // its height H (from `reference`) is under 0.1 m.
  static Result<FeatureStream> Create(const anim::Skeleton& skeleton, const anim::Pose& reference,
                                      const FeatureOptions& options, std::optional<double> floor,
                                      std::string_view source);

  // A pose of the skeleton at performance time t [s] (not before the previous push's). Returns
  // the feature frames due in (previous t, t] (at the first push: the frame at t), valid until
  // the next call: none when poses come faster than the feature rate, several when slower.
  std::span<const FeatureFrame> Push(const anim::Pose& pose, double t);
  // The lower level: one pose that is already at the feature rate (the next frame, 1 /
  // frame_rate after the previous one). ComputeFeatures runs on this.
  const FeatureFrame& Next(std::span<const Vec3> translations, std::span<const Quat> rotations,
                           double t);
  // Forgets the previous pose, the contact states and the clock (a new performance); H and a
  // given floor are kept, a floor taken from the first pose is taken again.
  void Reset();
  // Gives the floor [m] from now on, as if given at creation (a clip's estimate, which needs the
  // stream's body model first).
  void SetFloor(double floor) {
    floor_given_ = true;
    floor_ = floor;
  }

  double height() const { return height_; }  // [m] H
  double floor() const { return floor_; }    // [m] (after the first pose when not given)
  const anim::BodyModel& body() const { return body_; }

 private:
  FeatureStream() = default;

  FeatureOptions options_;
  anim::BodyModel body_;
  anim::Skeleton skeleton_;
  double height_ = 0;
  bool floor_given_ = false;
  double floor_ = 0;
  std::array<int, kNumEffectors> effector_bodies_{};  // index into body_.bodies
  int pelvis_ = 0, thigh_l_ = 0, thigh_r_ = 0;        // skeleton joints
  // state
  bool started_ = false;  // Next has run since Reset
  std::array<bool, kNumEffectors> contact_{};
  std::array<Vec3, kNumEffectors> previous_w_;
  std::array<Vec3, kNumEffectors> previous_h_;
  double start_time_ = 0;          // [s] of Push's first feature frame
  long next_frame_ = 0;            // the next feature frame due (Push)
  bool have_pose_ = false;         // Push has a previous pose
  double pose_time_ = 0;           // [s] of it
  anim::Pose pose_;                // the previous pushed pose
  anim::Pose sample_;              // scratch: the pose at a feature time
  std::vector<Transform> world_;   // scratch: FK
  FeatureFrame frame_;             // Next's result
  std::vector<FeatureFrame> due_;  // Push's result
};

// The frames [first, last] of a track (clamped to it), as a new track.
FeatureTrack SliceTrack(const FeatureTrack& track, int first, int last);

// The active part of a track: the frames between the first and the last at which the fastest
// effector moves faster than `share` (in (0, 1)) of its peak speed over the track, widened by
// `margin` [s] on each side. It cuts the standing still before and after an action, which would
// otherwise teach the recognizer that standing still is part of every action. Returns the frame
// range as {first, last}.
std::pair<int, int> ActiveRange(const FeatureTrack& track, double share = 0.2, double margin = 0.1);

}  // namespace tandem::recognition
