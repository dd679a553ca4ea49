#include "tandem/recognition/features.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mocap_data.h"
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
  EXPECT_EQ(slice.frame(0)[5], track->frame(first)[5]);
}

}  // namespace
}  // namespace tandem::recognition
