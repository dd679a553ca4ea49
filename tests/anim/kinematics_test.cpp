#include "tandem/anim/kinematics.h"

#include <gtest/gtest.h>

#include "authored.h"

namespace tandem::anim {
namespace {

using tandem::testing::ChainSkeleton;

TEST(KinematicsTest, RestPoseIsSumOfOffsets) {
  const Skeleton s = ChainSkeleton();
  ASSERT_TRUE(s.Validate());
  const auto world = ForwardKinematics(s, RestPose(s));
  EXPECT_LT((world[1].translation - Vec3(1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((world[2].translation - Vec3(1.5, 0, 0)).norm(), 1e-12);
  const auto tips = EndSitePositions(s, world);
  ASSERT_EQ(tips.size(), 1u);
  EXPECT_LT((tips[0] - Vec3(1.75, 0, 0)).norm(), 1e-12);
  EXPECT_NEAR(RestHeight(s), 0.0, 1e-12);
}

// Positions worked out by hand: root at (0, 0, 1) turned 90 degrees about Z, the upper joint
// bent 90 degrees about Z again.
TEST(KinematicsTest, HandComputedChain) {
  const Skeleton s = ChainSkeleton();
  Pose pose = RestPose(s);
  pose.translations[0] = Vec3(0, 0, 1);
  pose.rotations[0] = AxisRotation(2, kPi / 2);  // +X -> +Y
  pose.rotations[1] = AxisRotation(2, kPi / 2);  // +X -> +Y in the upper frame, so -X in world
  const auto world = ForwardKinematics(s, pose);
  // upper: root + R0 (1, 0, 0) = (0, 1, 1)
  EXPECT_LT((world[1].translation - Vec3(0, 1, 1)).norm(), 1e-12);
  // lower: upper + R0 R1 (0.5, 0, 0) = (0, 1, 1) + (-0.5, 0, 0)
  EXPECT_LT((world[2].translation - Vec3(-0.5, 1, 1)).norm(), 1e-12);
  const auto tips = EndSitePositions(s, world);
  EXPECT_LT((tips[0] - Vec3(-0.75, 1, 1)).norm(), 1e-12);
}

TEST(KinematicsTest, TiltedChainOutOfPlane) {
  const Skeleton s = ChainSkeleton();
  Pose pose = RestPose(s);
  pose.rotations[1] = AxisRotation(1, -kPi / 2);  // about Y by -90: +X -> +Z
  const auto world = ForwardKinematics(s, pose);
  EXPECT_LT((world[2].translation - Vec3(1, 0, 0.5)).norm(), 1e-12);
}

TEST(KinematicsTest, ClipMatchesPerFrame) {
  const Skeleton s = ChainSkeleton();
  Motion m = MakeRestMotion(s, 10.0, 3);
  m.rotation_frames()(1, 1) = AxisRotation(0, 0.5);
  m.translation_frames()(2, 0) = Vec3(0, 3, 0);
  const auto clip = ForwardKinematicsClip(m);
  ASSERT_EQ(clip.size(), 9u);
  for (int f = 0; f < 3; ++f) {
    const auto one = ForwardKinematics(s, m.frame(f));
    for (int j = 0; j < 3; ++j) {
      EXPECT_LT((clip[f * 3 + j].translation - one[j].translation).norm(), 1e-12);
    }
  }
  const Bounds b = MotionBounds(m);
  EXPECT_NEAR(b.max.y(), 3.0, 1e-12);
  EXPECT_NEAR(b.max.x(), 1.75, 1e-12);
}

TEST(SkeletonTest, ValidateRejectsBadOrderAndDuplicates) {
  Skeleton s = ChainSkeleton();
  EXPECT_TRUE(s.Validate());
  EXPECT_EQ(s.FindJoint("lower"), 2);
  EXPECT_EQ(s.FindJoint("missing"), -1);
  EXPECT_EQ(s.Children(0), std::vector<int>{1});
  EXPECT_EQ(s.num_channels(), 12);
  Skeleton bad_order = s;
  bad_order.parents[1] = 2;
  EXPECT_FALSE(bad_order.Validate());
  Skeleton dup = s;
  dup.names[2] = "upper";
  EXPECT_FALSE(dup.Validate());
  Skeleton sizes = s;
  sizes.end_sites.pop_back();
  EXPECT_FALSE(sizes.Validate());
}

}  // namespace
}  // namespace tandem::anim
