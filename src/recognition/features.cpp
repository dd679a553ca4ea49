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
// ankle at 4 % and the neck base at 86 % of stature). Measured in one pose (a clip's first frame).
double BodyHeight(const anim::BodyModel& body, const anim::Skeleton& skeleton,
                  const anim::Pose& pose) {
  const std::vector<Transform> world = anim::ForwardKinematics(skeleton, pose);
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

Result<FeatureStream> FeatureStream::Create(const anim::Skeleton& skeleton,
                                            const anim::Pose& reference,
                                            const FeatureOptions& options,
                                            std::optional<double> floor, std::string_view source) {
  TANDEM_ASSERT(options.Validate(), "invalid FeatureOptions");
  TANDEM_ASSERT(reference.num_joints() == skeleton.num_joints(), "reference is a skeleton pose");
  const std::string what = "cannot compute recognition features";
  // the effectors, found by the body model's structural mapping (any rig naming)
  auto body = anim::BuildBodyModel(skeleton, anim::ForwardKinematics(skeleton, reference));
  if (!body) {
    return Error{what, std::string(source),
                 "the skeleton lacks the end effectors recognition needs (head, two hands, two "
                 "feet): " +
                     body.error().why};
  }
  const double height = BodyHeight(*body, skeleton, reference);
  if (!(height > 0.1)) {
    return Error{what, std::string(source),
                 "the skeleton's height is " + std::to_string(height) +
                     " m; features are divided by it and need at least 0.1 m"};
  }
  FeatureStream s;
  s.options_ = options;
  s.body_ = std::move(*body);
  s.skeleton_ = skeleton;
  s.height_ = height;
  s.floor_given_ = floor.has_value();
  s.floor_ = floor.value_or(0.0);
  for (int e = 0; e < kNumEffectors; ++e) {
    s.effector_bodies_[e] = s.body_.segment_to_body[static_cast<int>(kEffectorSegments[e])];
  }
  s.pelvis_ = s.body_.body(anim::Segment::kPelvis).joint;
  s.thigh_l_ = s.body_.body(anim::Segment::kThighLeft).joint;
  s.thigh_r_ = s.body_.body(anim::Segment::kThighRight).joint;
  s.world_.resize(skeleton.num_joints());
  s.Reset();
  return s;
}

void FeatureStream::Reset() {
  started_ = false;
  contact_.fill(false);
  have_pose_ = false;
  next_frame_ = 0;
  if (!floor_given_) floor_ = 0;
}

const FeatureFrame& FeatureStream::Next(std::span<const Vec3> translations,
                                        std::span<const Quat> rotations, double t) {
  anim::ForwardKinematics(skeleton_, translations, rotations, world_);
  if (!started_ && !floor_given_) {
    // no clip to estimate the floor from: the performer starts standing on it
    floor_ = std::min(anim::LowestPoint(body_.body(anim::Segment::kFootLeft),
                                        world_[body_.body(anim::Segment::kFootLeft).joint]),
                      anim::LowestPoint(body_.body(anim::Segment::kFootRight),
                                        world_[body_.body(anim::Segment::kFootRight).joint]));
  }
  const Transform heading =
      BodyHeadingFrame(world_[pelvis_].translation, world_[thigh_l_].translation,
                       world_[thigh_r_].translation, floor_);
  const Transform to_heading = heading.Inverse();
  const double fps = options_.frame_rate;
  frame_.time = t;
  frame_.free = 0;
  for (int e = 0; e < kNumEffectors; ++e) {
    const anim::Body& b = body_.bodies[effector_bodies_[e]];
    const Vec3 p_w = world_[b.joint].translation;
    const Vec3 p_h = to_heading.Apply(p_w);
    // causal (backward) differences, so a live stream sees the same features as a file; the
    // first frame has no previous one (ComputeFeatures gives it frame 1's)
    const Vec3 v_h = started_ ? Vec3((p_h - previous_h_[e]) * fps) : Vec3::Zero();
    const double speed = started_ ? (p_w - previous_w_[e]).norm() * fps : 0.0;
    // contact (the effector's lowest geometry point near the floor and slow): D_t excludes it
    const double lowest = anim::LowestPoint(b, world_[b.joint]) - floor_;
    contact_[e] = anim::UpdateContact(options_.contacts, contact_[e], lowest, speed);
    if (!contact_[e]) frame_.free |= MaskOf(static_cast<Effector>(e));
    const Vec3 x = p_h / height_;
    const Vec3 v = v_h / height_ * options_.velocity_scale;
    for (int i = 0; i < 3; ++i) {
      frame_.w[e * kValuesPerEffector + i] = x[i];
      frame_.w[e * kValuesPerEffector + 3 + i] = v[i];
    }
    previous_w_[e] = p_w;
    previous_h_[e] = p_h;
  }
  started_ = true;
  return frame_;
}

std::span<const FeatureFrame> FeatureStream::Push(const anim::Pose& pose, double t) {
  TANDEM_ASSERT(pose.num_joints() == skeleton_.num_joints(), "a pose of the stream's skeleton");
  due_.clear();
  const double period = 1.0 / options_.frame_rate;
  if (!have_pose_) {
    due_.push_back(Next(pose.translations, pose.rotations, t));
    start_time_ = t;
    next_frame_ = 1;
  } else {
    TANDEM_ASSERT(t >= pose_time_, "poses in time order");
    // every feature time up to t, interpolated between the previous pose and this one as
    // anim::SampleMotion does. A billionth of a frame early counts (rounding of t); no more,
    // since file frame times such as 0.0333333 s put poses 33 ns a frame off the feature
    // times, and a frame taken early would be the pose rather than ResampleMotion's blend
    const double span = t - pose_time_;
    const std::size_t n = pose.translations.size();
    sample_.translations.resize(n);
    sample_.rotations.resize(n);
    for (double at = start_time_ + next_frame_ * period; at <= t + 1e-9 * period;
         at = start_time_ + ++next_frame_ * period) {
      const double w = span > 0 ? std::clamp((at - pose_time_) / span, 0.0, 1.0) : 1.0;
      for (std::size_t j = 0; j < n; ++j) {
        sample_.translations[j] = (1.0 - w) * pose_.translations[j] + w * pose.translations[j];
        sample_.rotations[j] = w == 0.0
                                   ? pose_.rotations[j]
                                   : pose_.rotations[j].slerp(w, pose.rotations[j]).normalized();
      }
      due_.push_back(Next(sample_.translations, sample_.rotations, at));
    }
  }
  have_pose_ = true;
  pose_time_ = t;
  pose_ = pose;
  return due_;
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
  // H from the first frame; the floor from the whole clip, which a stream cannot see
  auto stream =
      FeatureStream::Create(motion.skeleton, motion.frame(0), options, std::nullopt, source);
  if (!stream) return stream.error();
  const double floor = anim::EstimateFloorHeight(stream->body(), motion);
  stream->SetFloor(floor);

  FeatureTrack track;
  track.frame_rate = motion.frame_rate;
  track.height = stream->height();
  track.floor = floor;
  track.num_frames = motion.num_frames;
  track.start_time = start_time;
  track.values.assign(static_cast<std::size_t>(motion.num_frames) * kFeatureSize, 0.0);
  track.free.assign(motion.num_frames, 0);
  const auto t = motion.translation_frames();
  const auto r = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    const FeatureFrame& frame = stream->Next(t[f], r[f], f / motion.frame_rate);
    std::copy(frame.w.begin(), frame.w.end(),
              track.values.begin() + static_cast<std::ptrdiff_t>(f) * kFeatureSize);
    track.free[f] = frame.free;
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
  out.floor = track.floor;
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
