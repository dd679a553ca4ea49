#include "tandem/recognition/features.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "mocap_data.h"
#include "tandem/anim/sampling.h"
#include "tandem/io/bvh.h"

namespace tandem::recognition {
namespace {

anim::Motion Load(const std::string& name) {
  auto clip = io::ReadBvh(testing::MocapDir() / name);
  EXPECT_TRUE(clip.ok()) << clip.error().message();
  return clip->motion;
}

TEST(FeaturesTest, StandingPerformerHasFreeHandsAndPlantedFeet) {
  const auto track = ComputeFeatures(Load("bandai2_wave-right-hand_normal_001.bvh"), {}, "wave");
  ASSERT_TRUE(track.ok()) << track.error().message();
  EXPECT_EQ(track->frame_rate, 30.0);
  EXPECT_EQ(track->values.size(), static_cast<std::size_t>(track->num_frames) * kFeatureSize);
  int planted = 0;
  for (EffectorMask d : track->free) {
    EXPECT_TRUE(d & MaskOf(Effector::kHandRight));
    EXPECT_TRUE(d & MaskOf(Effector::kHead));
    planted += !(d & MaskOf(Effector::kFootLeft)) && !(d & MaskOf(Effector::kFootRight));
  }
  // waving while standing: both feet on the floor nearly all the time
  EXPECT_GT(planted, 0.9 * track->num_frames);
  // the waving hand is raised above the head in the middle of the clip: z / H
  const auto w = track->frame(track->num_frames / 2);
  const double hand_z = w[static_cast<int>(Effector::kHandRight) * kValuesPerEffector + 2];
  const double head_z = w[static_cast<int>(Effector::kHead) * kValuesPerEffector + 2];
  EXPECT_GT(hand_z, head_z);
  EXPECT_GT(head_z, 0.7);
  EXPECT_LT(head_z, 1.0);
}

TEST(FeaturesTest, HeightsOfDifferentRigsAreHumanSized) {
  // the features are divided by H: it must come out as a body size on every rig family
  for (const char* name : {"bandai2_walk_normal_001.bvh", "cmu_07_01_walk.bvh",
                           "cmu_12_01_walk_mbrelease.bvh", "cmu_02_05_punch_strike_iclone.bvh"}) {
    const auto track = ComputeFeatures(Load(name), {}, name);
    ASSERT_TRUE(track.ok()) << track.error().message();
    EXPECT_GT(track->height, 1.1) << name;
    EXPECT_LT(track->height, 2.1) << name;
  }
}

TEST(FeaturesTest, InvariantToWhereThePerformerStandsAndFaces) {
  anim::Motion motion = Load("bandai2_raise-up-both-hands_normal_001.bvh");
  const auto a = ComputeFeatures(motion, {}, "a");
  ASSERT_TRUE(a.ok());
  // move the whole capture 3 m away and turn it 100 degrees about the vertical
  const Quat turn(Eigen::AngleAxisd(100.0 * kPi / 180.0, Vec3::UnitZ()));
  auto t = motion.translation_frames();
  auto r = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    t(f, 0) = turn * t(f, 0) + Vec3(3.0, -1.0, 0.0);
    r(f, 0) = turn * r(f, 0);
  }
  const auto b = ComputeFeatures(motion, {}, "b");
  ASSERT_TRUE(b.ok());
  ASSERT_EQ(a->values.size(), b->values.size());
  for (std::size_t i = 0; i < a->values.size(); ++i) {
    ASSERT_NEAR(a->values[i], b->values[i], 1e-9) << i;
  }
  EXPECT_EQ(a->free, b->free);
}

TEST(FeaturesTest, SkeletonWithoutEffectorsIsAnErrorNamingTheClip) {
  const auto track =
      ComputeFeatures(Load("parser_pybvh_rotation_first_root.bvh"), {}, "fixture.bvh");
  ASSERT_FALSE(track.ok());
  EXPECT_EQ(track.error().where, "fixture.bvh");
  EXPECT_NE(track.error().why.find("end effectors"), std::string::npos) << track.error().why;
}

TEST(FeaturesTest, OneFrameClipIsAnError) {
  anim::Motion motion = Load("bandai2_walk_normal_001.bvh");
  motion.num_frames = 1;
  motion.translations.resize(motion.num_joints());
  motion.rotations.resize(motion.num_joints());
  const auto track = ComputeFeatures(motion, {}, "short.bvh");
  ASSERT_FALSE(track.ok());
  EXPECT_NE(track.error().why.find("at least 2 frames"), std::string::npos);
}

TEST(FeaturesTest, ActiveRangeCutsStandingStill) {
  // the punch take starts in a still guard stance
  const auto track = ComputeFeatures(Load("bandai1_punch_normal_001.bvh"), {}, "punch");
  ASSERT_TRUE(track.ok());
  const auto [first, last] = ActiveRange(*track);
  EXPECT_GT(first, 5);
  EXPECT_GT(last, first + 100);
  const FeatureTrack slice = SliceTrack(*track, first, last);
  EXPECT_EQ(slice.num_frames, last - first + 1);
  EXPECT_NEAR(slice.start_time, track->start_time + first / 30.0, 1e-12);
  EXPECT_EQ(slice.floor, track->floor);
  EXPECT_EQ(slice.frame(0)[5], track->frame(first)[5]);
}

// The stream fed a clip's frames one at a time (at the capture's 120 Hz) gives the features
// ComputeFeatures gives the whole clip: the same per-frame code, and the stream's resampling to
// 30 Hz is anim::ResampleMotion's interpolation. The tolerance, 1e-9, is rounding: the stream's
// interpolation weight (t - t_prev) / (t_next - t_prev) and SampleMotion's frac(t * rate) differ
// in the last bits, and velocities multiply position differences by 30 Hz * 0.02 s / H. Frame 0
// differs by design: ComputeFeatures gives it frame 1's velocities, a stream cannot.
TEST(FeatureStreamTest, FeedingAClipFrameByFrameGivesComputeFeatures) {
  const anim::Motion clip = Load("bandai2_raise-up-right-hand_normal_001.bvh");
  const auto track = ComputeFeatures(clip, {}, "raise");
  ASSERT_TRUE(track.ok()) << track.error().message();
  const int leading = anim::LeadingPoseFrames(clip);
  auto stream =
      FeatureStream::Create(clip.skeleton, clip.frame(leading), {}, track->floor, "raise");
  ASSERT_TRUE(stream.ok()) << stream.error().message();
  EXPECT_DOUBLE_EQ(stream->height(), track->height);
  std::vector<FeatureFrame> frames;
  for (int f = leading; f < clip.num_frames; ++f) {
    for (const FeatureFrame& out : stream->Push(clip.frame(f), (f - leading) / clip.frame_rate)) {
      frames.push_back(out);
    }
  }
  // ResampleMotion's last frame may lie just past the last pose (the file's 0.0333333 s frame
  // time: 30.00003 Hz), which it clamps to; a stream has not seen a pose at or after it yet
  ASSERT_GE(static_cast<int>(frames.size()), track->num_frames - 1);
  ASSERT_LE(static_cast<int>(frames.size()), track->num_frames);
  double worst = 0;
  for (int f = 0; f < static_cast<int>(frames.size()); ++f) {
    EXPECT_NEAR(frames[f].time, f / 30.0, 1e-9);
    EXPECT_EQ(frames[f].free, track->free[f]) << f;
    for (int i = 0; i < kFeatureSize; ++i) {
      if (f == 0 && i % kValuesPerEffector >= 3) continue;  // velocities of frame 0
      worst = std::max(worst, std::abs(frames[f].w[i] - track->frame(f)[i]));
    }
  }
  EXPECT_LT(worst, 1e-9);
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", worst);
  RecordProperty("largest_difference", text);
  // a new performance: the same frames again give the same features
  stream->Reset();
  const auto again = stream->Push(clip.frame(leading), 0.0);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].w, frames[0].w);
}

TEST(FeatureStreamTest, SlowPosesGiveSeveralFramesFastOnesNone) {
  const anim::Motion clip = Load("bandai2_wave-right-hand_normal_001.bvh");
  auto stream = FeatureStream::Create(clip.skeleton, clip.frame(0), {}, std::nullopt, "wave");
  ASSERT_TRUE(stream.ok());
  // the floor from the first pose: the standing performer's feet are planted there
  const auto first = stream->Push(clip.frame(0), 0.0);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_FALSE(first[0].free & MaskOf(Effector::kFootLeft));
  EXPECT_FALSE(first[0].free & MaskOf(Effector::kFootRight));
  EXPECT_TRUE(first[0].free & MaskOf(Effector::kHandRight));
  EXPECT_EQ(stream->Push(clip.frame(1), 0.01).size(), 0u);  // 100 Hz: the next is at 1/30 s
  EXPECT_EQ(stream->Push(clip.frame(12), 0.1).size(), 3u);  // 1/30, 2/30 and 3/30 s
  const auto due = stream->Push(clip.frame(24), 0.2);       // 4/30 .. 6/30 s
  ASSERT_EQ(due.size(), 3u);
  EXPECT_NEAR(due.back().time, 0.2, 1e-12);
  EXPECT_FALSE(due.back().free & MaskOf(Effector::kFootLeft));
}

TEST(FeatureStreamTest, SkeletonWithoutEffectorsIsAnErrorNamingTheSource) {
  const anim::Motion clip = Load("parser_pybvh_rotation_first_root.bvh");
  const auto stream = FeatureStream::Create(clip.skeleton, clip.frame(0), {}, 0.0, "performer 2");
  ASSERT_FALSE(stream.ok());
  EXPECT_EQ(stream.error().where, "performer 2");
  EXPECT_NE(stream.error().why.find("end effectors"), std::string::npos);
}

}  // namespace
}  // namespace tandem::recognition
