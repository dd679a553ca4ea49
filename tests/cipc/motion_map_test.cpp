// Motion planning (Section 5.2): roots on the pendulum frames, the footstep pattern and leg IK,
// and the stitch baseline, on one salsa take.
#include "tandem/cipc/motion_map.h"

#include <gtest/gtest.h>

#include <cmath>

#include "authored.h"
#include "mocap_data.h"
#include "tandem/anim/kinematics.h"
#include "tandem/io/bvh.h"

namespace tandem::cipc {
namespace {

TEST(GroundMap, BetweenTakesOneFrameOntoTheOther) {
  const GroundFrame from{.origin = Vec2(1, 2), .heading = 0.3};
  const GroundFrame to{.origin = Vec2(-0.5, 4), .heading = 2.0};
  const GroundMap m = GroundMap::Between(from, to);
  EXPECT_LT((m.Apply(from.origin) - to.origin).norm(), 1e-12);
  // a point 1 m ahead of `from` lands 1 m ahead of `to`
  const Vec2 ahead = from.origin + Vec2(std::cos(from.heading), std::sin(from.heading));
  const Vec2 mapped = m.Apply(ahead);
  EXPECT_LT((mapped - (to.origin + Vec2(std::cos(to.heading), std::sin(to.heading)))).norm(),
            1e-12);
  EXPECT_NEAR(m.angle, 1.7, 1e-12);
  // headings a turn apart map by the short way
  EXPECT_NEAR(GroundMap::Between({.heading = 3.0}, {.heading = -3.0}).angle, 2 * kPi - 6.0, 1e-12);
}

class MotionMapTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto clip = io::ReadBvh(testing::MocapDir() / "cmu_60_10_salsa_take10_personA_scaled.bvh");
    ASSERT_TRUE(clip.ok());
    auto c = PrepareCharacter(clip->motion, "A");
    ASSERT_TRUE(c.ok()) << c.error().message();
    character_ = new CapturedCharacter(std::move(*c));
  }
  static void TearDownTestSuite() { delete character_; }
  static inline CapturedCharacter* character_ = nullptr;

  // Pendulum frames that follow the captured root at frame f (any frames would do for the
  // reference: only the map between reference and plan matters).
  static PendulumFrames Frames(int f, const Vec2& shift = Vec2::Zero(), double turn = 0) {
    const Vec2 root = character_->joint_w(f, 0).translation.head<2>();
    return {.com = {.origin = root + shift, .heading = turn},
            .cart = {.origin = root + shift, .heading = turn}};
  }
};

TEST_F(MotionMapTest, SupportPhasesComeFromTheCapture) {
  const CapturedCharacter& c = *character_;
  int supports = 0;
  for (int k = 0; k < 2; ++k) {
    for (int f = 1; f < c.num_frames(); ++f) {
      if (c.contact[k][f] && !c.contact[k][f - 1]) {
        ++supports;
        EXPECT_EQ(c.touch_down[k][f], f);
      }
      if (c.contact[k][f] && c.contact[k][f - 1]) {
        EXPECT_EQ(c.touch_down[k][f], c.touch_down[k][f - 1]);
      }
      if (!c.contact[k][f]) {
        EXPECT_TRUE(c.touch_down[k][f] < 0 || c.touch_down[k][f] > f);
        EXPECT_LT(c.lift_off[k][f], f);
      }
    }
  }
  EXPECT_GT(supports, 10);  // ten seconds of salsa steps
}

// Stitching an unedited plan is the capture; the footstep pattern keeps the root and holds each
// support foot where it landed, within what the captured foot slid in its support phases.
TEST_F(MotionMapTest, UneditedPlanGivesTheCapture) {
  const CapturedCharacter& c = *character_;
  for (MappingMode mode : {MappingMode::kFootsteps, MappingMode::kStitch}) {
    MotionMapper mapper(c, mode);
    std::array<Vec3, 2> last{Vec3::Zero(), Vec3::Zero()};
    for (int f = 0; f < 360; ++f) {
      const MappedFrame m = mapper.Map(f, Frames(f), Frames(f));
      const std::vector<Transform> world = anim::ForwardKinematics(c.motion.skeleton, m.pose);
      double worst = 0;
      for (int j = 0; j < c.motion.num_joints(); ++j) {
        worst = std::max(worst, (world[j].translation - c.joint_w(f, j).translation).norm());
      }
      EXPECT_LT((world[0].translation - c.joint_w(f, 0).translation).norm(), 1e-9);
      EXPECT_LT(worst, mode == MappingMode::kStitch ? 1e-9 : 0.05) << "frame " << f;
      if (mode == MappingMode::kFootsteps) {
        EXPECT_LT(m.ik_error, 2e-3) << "frame " << f;
        for (int k = 0; k < 2; ++k) {
          if (f > 0 && c.contact[k][f] && c.contact[k][f - 1]) {
            EXPECT_LT((m.foot_w[k] - last[k]).head<2>().norm(), 1e-3) << "frame " << f;
          }
        }
      }
      last = m.foot_w;
    }
  }
}

// The planned pendulum drifts away from the reference at 0.1 m/s and turns at 0.1 rad/s: the
// stitched feet slide with it; the footstep pattern keeps each support foot in place.
TEST_F(MotionMapTest, FootstepsPinSupportFeetWhereStitchingSlides) {
  const CapturedCharacter& c = *character_;
  MotionMapper steps(c, MappingMode::kFootsteps);
  MotionMapper stitch(c, MappingMode::kStitch);
  const double dt = 1.0 / c.motion.frame_rate;
  std::array<std::array<Vec3, 2>, 2> last;
  for (auto& mode : last) mode.fill(Vec3::Zero());
  std::array<double, 2> travel{};
  long held = 0;
  double lowest = 1e9;
  for (int f = 0; f < 480; ++f) {
    const PendulumFrames planned = Frames(f, Vec2(0.1 * f * dt, 0), 0.1 * f * dt);
    const std::array<MappedFrame, 2> m{steps.Map(f, Frames(f), planned),
                                       stitch.Map(f, Frames(f), planned)};
    lowest = std::min(lowest, m[0].lowest_foot_above_floor);
    for (int k = 0; k < 2; ++k) {
      // no jumps: a foot moves per frame at most what the captured one does plus the drift
      if (f > 0) {
        const double captured = (c.joint_w(f, c.foot_joint[k]).translation -
                                 c.joint_w(f - 1, c.foot_joint[k]).translation)
                                    .norm();
        EXPECT_LT((m[0].foot_w[k] - last[0][k]).norm(), captured + 0.01) << "frame " << f;
      }
      const bool in_support = f > 0 && c.contact[k][f] && c.contact[k][f - 1];
      for (int mode = 0; mode < 2; ++mode) {
        if (in_support) travel[mode] += (m[mode].foot_w[k] - last[mode][k]).head<2>().norm();
        last[mode][k] = m[mode].foot_w[k];
      }
      if (in_support) ++held;
    }
  }
  ASSERT_GT(held, 100);
  EXPECT_LT(travel[0] / held, 0.2 * travel[1] / held)
      << "footsteps " << travel[0] / held << " m, stitch " << travel[1] / held << " m";
  EXPECT_GT(lowest, -0.01);
}

TEST(PrepareCharacter, NamesTheTakeWithoutLegs) {
  anim::Motion motion = anim::MakeRestMotion(testing::ChainSkeleton(), 30, 3);
  auto c = PrepareCharacter(motion, "chain.bvh");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.error().where, "chain.bvh");
  EXPECT_NE(c.error().why.find("body model"), std::string::npos) << c.error().why;
  auto one = PrepareCharacter(anim::MakeRestMotion(testing::ChainSkeleton(), 30, 1), "one.bvh");
  ASSERT_FALSE(one.ok());
  EXPECT_NE(one.error().why.find("1 frame"), std::string::npos);
  auto mass = PrepareCharacter(motion, "x", {.total_mass = 0});
  ASSERT_FALSE(mass.ok());
  EXPECT_EQ(mass.error().where, "total_mass");
}

}  // namespace
}  // namespace tandem::cipc
