#include "tandem/anim/sampling.h"

#include <gtest/gtest.h>

#include "authored.h"

namespace tandem::anim {
namespace {

using tandem::testing::ChainSkeleton;

// A motion turning the root at a constant rate about a fixed axis and sliding it along X.
Motion ConstantSpin(double rate, const Vec3& axis, double fps, int frames) {
  Motion m = MakeRestMotion(ChainSkeleton(), fps, frames);
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    m.rotation_frames()(f, 0) = RotationVectorToQuat(axis.normalized() * rate * t);
    m.translation_frames()(f, 0) = Vec3(2.0 * t, 0, 0);
  }
  return m;
}

TEST(SamplingTest, SlerpBetweenFramesFollowsConstantRotation) {
  const Vec3 axis = Vec3(1, 2, 3).normalized();
  const Motion m = ConstantSpin(1.5, axis, 30.0, 31);
  for (double t : {0.0, 0.01, 0.3333, 0.5, 0.77, 1.0}) {
    const Pose p = SampleMotion(m, t);
    const Quat expected = RotationVectorToQuat(axis * 1.5 * t);
    EXPECT_LT(QuatAngularDistance(p.rotations[0], expected), 1e-9) << "t=" << t;
    EXPECT_NEAR(p.translations[0].x(), 2.0 * t, 1e-12);
  }
}

TEST(SamplingTest, ClampsOutsideTheClip) {
  const Motion m = ConstantSpin(1.0, Vec3::UnitZ(), 10.0, 11);
  EXPECT_LT(QuatAngularDistance(SampleMotion(m, -5.0).rotations[0], Quat::Identity()), 1e-12);
  EXPECT_LT(QuatAngularDistance(SampleMotion(m, 50.0).rotations[0], AxisRotation(2, 1.0)), 1e-9);
}

TEST(SamplingTest, ShortestArcAcrossSignFlip) {
  Motion m = MakeRestMotion(ChainSkeleton(), 1.0, 2);
  const Quat a = AxisRotation(2, 0.2);
  const Quat b = AxisRotation(2, 0.4);
  m.rotation_frames()(0, 0) = a;
  m.rotation_frames()(1, 0) = Quat(-b.w(), -b.x(), -b.y(), -b.z());  // same rotation as b
  EXPECT_LT(QuatAngularDistance(SampleMotion(m, 0.5).rotations[0], AxisRotation(2, 0.3)), 1e-9);
}

TEST(SamplingTest, ResampleKeepsDurationAndMotion) {
  const Vec3 axis = Vec3::UnitY();
  const Motion m = ConstantSpin(2.0, axis, 120.0, 121);
  const Motion r = ResampleMotion(m, 30.0);
  EXPECT_EQ(r.num_frames, 31);
  EXPECT_DOUBLE_EQ(r.frame_rate, 30.0);
  EXPECT_NEAR(r.duration(), m.duration(), 1e-12);
  for (int f = 0; f < r.num_frames; ++f) {
    EXPECT_LT(
        QuatAngularDistance(r.rotation_frames()(f, 0), RotationVectorToQuat(axis * 2.0 * f / 30.0)),
        1e-9);
  }
  // upsampling to a rate that does not divide the duration stops at or before the end
  const Motion up = ResampleMotion(m, 47.0);
  EXPECT_EQ(up.num_frames, 48);
  EXPECT_LE(up.duration(), m.duration());
}

TEST(SamplingTest, ExtractRangeCopiesFrames) {
  const Motion m = ConstantSpin(1.0, Vec3::UnitZ(), 10.0, 21);
  const Motion cut = ExtractRange(m, 0.5, 1.0);
  EXPECT_EQ(cut.num_frames, 6);
  EXPECT_LT(QuatAngularDistance(cut.rotation_frames()(0, 0), m.rotation_frames()(5, 0)), 1e-15);
  EXPECT_EQ(ExtractRange(m, 0.0, 100.0).num_frames, 21);
  EXPECT_EQ(ExtractRange(m, 0.55, 0.58).num_frames, 1);
}

}  // namespace
}  // namespace tandem::anim
