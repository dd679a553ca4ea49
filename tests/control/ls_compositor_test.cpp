#include "tandem/control/ls_compositor.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tandem::control {
namespace {

// root(0) - spine(1) - head(2); spine - arm(3) - hand(4) - finger(5);
// root - leg_l(6) - foot_l(7); root - leg_r(8) - foot_r(9)
anim::Skeleton Figure() {
  anim::Skeleton s;
  s.names = {"root",   "spine", "head",   "arm",   "hand",
             "finger", "leg_l", "foot_l", "leg_r", "foot_r"};
  s.parents = {-1, 0, 1, 1, 3, 4, 0, 6, 0, 8};
  s.rest_offsets.assign(10, Vec3(0, 0, 0.1));
  s.channels.assign(10, {});
  s.end_sites.assign(10, std::nullopt);
  return s;
}

const std::vector<int> kEffectors = {2, 4, 7, 9};  // head, hand, feet

TEST(LsCompositorTest, PerformerStandingCharacterHanging) {
  // performer: feet on the floor; character: hand on the bar, feet free
  const std::vector<std::uint8_t> performer = {0, 0, 1, 1};
  const std::vector<std::uint8_t> character = {0, 1, 0, 0};
  const std::vector<double> x = LsWeights(Figure(), kEffectors, performer, character);
  const std::vector<double> expected = {0.5, 0, 0, 0, 0, 0, 1, 1, 1, 1};
  ASSERT_EQ(x.size(), expected.size());
  for (std::size_t j = 0; j < x.size(); ++j) EXPECT_DOUBLE_EQ(x[j], expected[j]) << j;
}

TEST(LsCompositorTest, SameConstraintsEverywhereIsLiteral) {
  // both standing: nothing is constrained for the performer and free for the character
  const std::vector<std::uint8_t> both = {0, 0, 1, 1};
  for (double v : LsWeights(Figure(), kEffectors, both, both)) EXPECT_EQ(v, 0.0);
  // performer constrained everywhere, character free everywhere: all symbolic
  const std::vector<std::uint8_t> all = {1, 1, 1, 1};
  const std::vector<std::uint8_t> none = {0, 0, 0, 0};
  for (double v : LsWeights(Figure(), kEffectors, all, none)) EXPECT_EQ(v, 1.0);
}

TEST(LsCompositorTest, ComposeEndsAreTheTwoPoses) {
  anim::Pose rt = anim::RestPose(Figure());
  anim::Pose ex = rt;
  rt.translations[0] = Vec3(1, 2, 0.9);
  ex.translations[0] = Vec3(-3, 0, 0.5);
  for (int j = 0; j < rt.num_joints(); ++j) {
    rt.rotations[j] = AxisRotation(0, 0.1 * j);
    ex.rotations[j] = AxisRotation(1, -0.2 * j);
    ex.translations[j] += Vec3(0, 0, 0.05 * (j > 0));
  }
  const std::vector<double> zeros(10, 0.0);
  const std::vector<double> ones(10, 1.0);
  const anim::Pose literal = ComposeLsPose(rt, ex, zeros);
  const anim::Pose symbolic = ComposeLsPose(rt, ex, ones);
  for (int j = 0; j < rt.num_joints(); ++j) {
    EXPECT_LT(QuatAngularDistance(literal.rotations[j], rt.rotations[j]), 1e-12);
    EXPECT_LT(QuatAngularDistance(symbolic.rotations[j], ex.rotations[j]), 1e-12);
    if (j > 0) {
      EXPECT_TRUE(symbolic.translations[j].isApprox(ex.translations[j]));
    }
  }
  // the root stays where the performer is unless asked otherwise
  EXPECT_TRUE(symbolic.translations[0].isApprox(rt.translations[0]));
  const anim::Pose moved = ComposeLsPose(rt, ex, ones, {.blend_root_translation = true});
  EXPECT_TRUE(moved.translations[0].isApprox(ex.translations[0]));
}

TEST(LsCompositorTest, HalfWayIsHalfTheAngleTheShortWay) {
  anim::Pose rt = anim::RestPose(Figure());
  anim::Pose ex = rt;
  ex.rotations[4] = Quat(-AxisRotation(2, 1.0).coeffs());  // same rotation, other sign
  std::vector<double> x(10, 0.0);
  x[4] = 0.5;
  const anim::Pose q = ComposeLsPose(rt, ex, x);
  EXPECT_NEAR(QuatAngularDistance(q.rotations[4], AxisRotation(2, 0.5)), 0.0, 1e-12);
  EXPECT_NEAR(q.rotations[4].norm(), 1.0, 1e-12);
}

TEST(LsCompositorTest, SmoothingReachesHalfWayInOneHalflife) {
  std::vector<double> x = {0.0, 1.0};
  const std::vector<double> target = {1.0, 0.0};
  SmoothLsWeights(x, target, 0.1, 0.1);
  EXPECT_NEAR(x[0], 0.5, 1e-12);
  EXPECT_NEAR(x[1], 0.5, 1e-12);
  for (int i = 0; i < 200; ++i) SmoothLsWeights(x, target, 0.01, 0.1);
  EXPECT_NEAR(x[0], 1.0, 1e-6);
  SmoothLsWeights(x, std::vector<double>{0.25, 0.75}, 0.01, 0.0);  // no smoothing: jumps
  EXPECT_EQ(x[0], 0.25);
  EXPECT_EQ(x[1], 0.75);
}

}  // namespace
}  // namespace tandem::control
