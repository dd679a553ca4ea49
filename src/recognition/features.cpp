#include "tandem/recognition/features.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "tandem/anim/body_model.h"
#include "tandem/anim/kinematics.h"
#include "tandem/anim/sampling.h"
#include "tandem/anim/skeleton.h"
#include "tandem/core/assert.h"

namespace tandem::recognition {
namespace {

constexpr anim::Segment kEffectorSegments[kNumEffectors] = {
    anim::Segment::kHead, anim::Segment::kHandLeft, anim::Segment::kHandRight,
    anim::Segment::kFootLeft, anim::Segment::kFootRight};

// The heading frame from the body's geometry rather than the root joint's rotation: capture
// rigs put the pelvis joint's rest frame at arbitrary angles, so the root's yaw means different
// things on different rigs, but "forward" = left-hip-to-right-hip rotated a quarter turn about Z
// means the same on all of them. Origin: the pelvis projected on the floor.
Transform BodyHeadingFrame(const Vec3& pelvis_w, const Vec3& thigh_left_w,
                           const Vec3& thigh_right_w, double floor) {
  Vec3 left = thigh_left_w - thigh_right_w;
  left.z() = 0;
  if (left.norm() < 1e-9) left = Vec3::UnitY();
  left.normalize();
  const Vec3 forward = left.cross(Vec3::UnitZ());  // forward x up = left
  Mat3 axes;
  axes.col(0) = forward;
  axes.col(1) = left;
  axes.col(2) = Vec3::UnitZ();
  return Transform{Quat(axes), Vec3(pelvis_w.x(), pelvis_w.y(), floor)};
}

// [m] H: the body's standing height from its bone lengths, so it does not depend on the posture
// of any frame or on how a rig's rest pose stands: thigh + shank (hip to ankle, mean of both legs)
// plus pelvis to neck, over 0.82 (that sum is about 82 % of stature; anthropometric tables put the
// ankle at 4 % and the neck base at 86 % of stature). Measured at the first frame.
double BodyHeight(const anim::BodyModel& body, const anim::Motion& motion) {
  const std::vector<Transform> world = anim::ForwardKinematics(motion.skeleton, motion.frame(0));
  const auto at = [&](anim::Segment s) { return world[body.body(s).joint].translation; };
  using anim::Segment;
  const double leg_l = (at(Segment::kShankLeft) - at(Segment::kThighLeft)).norm() +
                       (at(Segment::kFootLeft) - at(Segment::kShankLeft)).norm();
  const double leg_r = (at(Segment::kShankRight) - at(Segment::kThighRight)).norm() +
                       (at(Segment::kFootRight) - at(Segment::kShankRight)).norm();
  const double trunk = (at(Segment::kHead) - at(Segment::kPelvis)).norm();
  return (0.5 * (leg_l + leg_r) + trunk) / 0.82;
}

}  // namespace

std::string_view EffectorName(Effector effector) {
  switch (effector) {
    case Effector::kHead:
      return "head";
    case Effector::kHandLeft:
      return "hand_l";
    case Effector::kHandRight:
      return "hand_r";
    case Effector::kFootLeft:
      return "foot_l";
    case Effector::kFootRight:
      return "foot_r";
  }
  return "?";
}

bool FeatureOptions::Validate() const {
  return frame_rate > 0 && velocity_scale > 0 && contacts.Validate();
}

Result<FeatureTrack> ComputeFeatures(const anim::Motion& source_motion,
                                     const FeatureOptions& options, std::string_view source) {
  TANDEM_ASSERT(options.Validate(), "invalid FeatureOptions");
  const std::string what = "cannot compute recognition features";
  if (source_motion.num_frames < 2) {
    return Error{what, std::string(source), "the clip needs at least 2 frames"};
  }
  // skip a pasted-in T-pose, then resample to the recognition rate
  const int leading = anim::LeadingPoseFrames(source_motion);
  const double start_time = leading / source_motion.frame_rate;
  const anim::Motion trimmed =
      leading > 0 ? anim::ExtractRange(source_motion, start_time, source_motion.duration())
                  : source_motion;
  const anim::Motion motion = anim::ResampleMotion(trimmed, options.frame_rate);
  if (motion.num_frames < 2) {
    return Error{what, std::string(source), "the clip is shorter than two recognition frames"};
  }

  // the effectors, found by the body model's structural mapping (any rig naming)
  auto body = anim::BuildBodyModel(motion.skeleton,
                                   anim::ForwardKinematics(motion.skeleton, motion.frame(0)));
  if (!body) {
    return Error{what, std::string(source),
                 "the skeleton lacks the end effectors recognition needs (head, two hands, two "
                 "feet): " +
                     body.error().why};
  }
  const double height = BodyHeight(*body, motion);
  if (!(height > 0.1)) {
    return Error{what, std::string(source),
                 "the skeleton's height is " + std::to_string(height) +
                     " m; features are divided by it and need at least 0.1 m"};
  }
  const double floor = anim::EstimateFloorHeight(*body, motion);

  FeatureTrack track;
  track.frame_rate = motion.frame_rate;
  track.height = height;
  track.num_frames = motion.num_frames;
  track.start_time = start_time;
  track.values.assign(static_cast<std::size_t>(motion.num_frames) * kFeatureSize, 0.0);
  track.free.assign(motion.num_frames, 0);

  const int pelvis = body->body(anim::Segment::kPelvis).joint;
  const int thigh_l = body->body(anim::Segment::kThighLeft).joint;
  const int thigh_r = body->body(anim::Segment::kThighRight).joint;
  std::array<bool, kNumEffectors> contact{};
  std::array<Vec3, kNumEffectors> previous_w;
  std::array<Vec3, kNumEffectors> previous_h;
  std::vector<Transform> world(motion.num_joints());
  const auto t = motion.translation_frames();
  const auto r = motion.rotation_frames();
  const double fps = motion.frame_rate;
  for (int f = 0; f < motion.num_frames; ++f) {
    anim::ForwardKinematics(motion.skeleton, t[f], r[f], world);
    const Transform heading = BodyHeadingFrame(
        world[pelvis].translation, world[thigh_l].translation, world[thigh_r].translation, floor);
    const Transform to_heading = heading.Inverse();
    double* w = track.values.data() + static_cast<std::size_t>(f) * kFeatureSize;
    EffectorMask free = 0;
    for (int e = 0; e < kNumEffectors; ++e) {
      const anim::Body& b = body->body(kEffectorSegments[e]);
      const Vec3 p_w = world[b.joint].translation;
      const Vec3 p_h = to_heading.Apply(p_w);
      // causal (backward) differences, so a live stream sees the same features as a file;
      // frame 0 borrows frame 1's below
      const Vec3 v_h = f > 0 ? Vec3((p_h - previous_h[e]) * fps) : Vec3::Zero();
      const double speed = f > 0 ? (p_w - previous_w[e]).norm() * fps : 0.0;
      // contact (the effector's lowest geometry point near the floor and slow): D_t excludes it
      const double lowest = anim::LowestPoint(b, world[b.joint]) - floor;
      contact[e] = anim::UpdateContact(options.contacts, contact[e], lowest, speed);
      if (!contact[e]) free |= MaskOf(static_cast<Effector>(e));
      const Vec3 x = p_h / height;
      const Vec3 v = v_h / height * options.velocity_scale;
      for (int i = 0; i < 3; ++i) {
        w[e * kValuesPerEffector + i] = x[i];
        w[e * kValuesPerEffector + 3 + i] = v[i];
      }
      previous_w[e] = p_w;
      previous_h[e] = p_h;
    }
    track.free[f] = free;
  }
  // frame 0 has no previous frame: give it frame 1's velocities
  for (int e = 0; e < kNumEffectors; ++e) {
    for (int i = 3; i < 6; ++i) {
      track.values[e * kValuesPerEffector + i] =
          track.values[kFeatureSize + e * kValuesPerEffector + i];
    }
  }
  return track;
}

FeatureTrack SliceTrack(const FeatureTrack& track, int first, int last) {
  first = std::clamp(first, 0, std::max(0, track.num_frames - 1));
  last = std::clamp(last, first, std::max(0, track.num_frames - 1));
  FeatureTrack out;
  out.frame_rate = track.frame_rate;
  out.height = track.height;
  out.num_frames = track.num_frames == 0 ? 0 : last - first + 1;
  out.start_time = track.start_time + first / track.frame_rate;
  out.values.assign(track.values.begin() + static_cast<std::ptrdiff_t>(first) * kFeatureSize,
                    track.values.begin() + static_cast<std::ptrdiff_t>(last + 1) * kFeatureSize);
  out.free.assign(track.free.begin() + first, track.free.begin() + last + 1);
  return out;
}

std::pair<int, int> ActiveRange(const FeatureTrack& track, double share, double margin) {
  TANDEM_ASSERT(share > 0 && share < 1, "share in (0, 1)");
  if (track.num_frames == 0) return {0, -1};
  // the fastest effector's speed per frame (velocity block norms)
  std::vector<double> speed(track.num_frames, 0.0);
  for (int f = 0; f < track.num_frames; ++f) {
    const auto w = track.frame(f);
    for (int e = 0; e < kNumEffectors; ++e) {
      const double* v = w.data() + e * kValuesPerEffector + 3;
      speed[f] = std::max(speed[f], std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
    }
  }
  // the 95th percentile rather than the maximum, so one glitched frame does not set the scale
  std::vector<double> sorted = speed;
  const std::size_t k = static_cast<std::size_t>(0.95 * (sorted.size() - 1));
  std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
  const double peak = sorted[k];
  int first = 0;
  int last = track.num_frames - 1;
  while (first < last && speed[first] <= share * peak) ++first;
  while (last > first && speed[last] <= share * peak) --last;
  const int pad = static_cast<int>(std::lround(margin * track.frame_rate));
  return {std::max(0, first - pad), std::min(track.num_frames - 1, last + pad)};
}

}  // namespace tandem::recognition
