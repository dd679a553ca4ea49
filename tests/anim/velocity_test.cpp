#include "tandem/anim/velocity.h"

#include <gtest/gtest.h>

#include "authored.h"

namespace tandem::anim {
namespace {

using tandem::testing::ChainSkeleton;

TEST(VelocityTest, ConstantAngularVelocityAboutAnAxis) {
  const Vec3 omega = Vec3(0.3, -1.2, 2.0);  // [rad/s]
  const double fps = 60.0;
  Motion m = MakeRestMotion(ChainSkeleton(), fps, 61);
  for (int f = 0; f < m.num_frames; ++f) {
    const double t = f / fps;
    m.rotation_frames()(f, 0) = RotationVectorToQuat(omega * t);
    m.translation_frames()(f, 0) = Vec3(1.0 * t, 0.5 * t, -0.25 * t);
  }
  const MotionVelocities v = ComputeVelocities(m);
  ASSERT_EQ(v.num_frames, 61);
  for (int f = 0; f < m.num_frames; ++f) {
    // the root's world and local angular velocity are both omega, at every frame
    EXPECT_LT((v.angular_w[f * 3 + 0] - omega).norm(), 1e-9) << "f=" << f;
    EXPECT_LT((v.angular_l[f * 3 + 0] - omega).norm(), 1e-9) << "f=" << f;
    EXPECT_LT((v.linear_w[f * 3 + 0] - Vec3(1.0, 0.5, -0.25)).norm(), 1e-9);
    // the child's world angular velocity is the root's; it has no local motion
    EXPECT_LT((v.angular_w[f * 3 + 1] - omega).norm(), 1e-9);
    EXPECT_LT(v.angular_l[f * 3 + 1].norm(), 1e-12);
  }
}

TEST(VelocityTest, LinearVelocityOfRotatingChildIsOmegaCrossR) {
  // root spins about Z at w; the upper joint sits 1 m out, so it moves at w along the tangent
  const double w = 0.5;
  const double fps = 1000.0;
  Motion m = MakeRestMotion(ChainSkeleton(), fps, 101);
  for (int f = 0; f < m.num_frames; ++f) {
    m.rotation_frames()(f, 0) = AxisRotation(2, w * f / fps);
  }
  const MotionVelocities v = ComputeVelocities(m);
  const int f = 50;
  const double a = w * f / fps;
  const Vec3 expected = Vec3(0, 0, w).cross(Vec3(std::cos(a), std::sin(a), 0));
  EXPECT_LT((v.linear_w[f * 3 + 1] - expected).norm(), 1e-6);
}

TEST(VelocityTest, SingleFrameHasZeroVelocity) {
  const MotionVelocities v = ComputeVelocities(MakeRestMotion(ChainSkeleton(), 30.0, 1));
  ASSERT_EQ(v.linear_w.size(), 3u);
  EXPECT_EQ(v.angular_w[0], Vec3::Zero());
}

}  // namespace
}  // namespace tandem::anim
