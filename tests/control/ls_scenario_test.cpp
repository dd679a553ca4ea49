// Issue 5's LS scenario on one capture (CMU 01_14, a playground climb, iClone rig): a performer
// standing on the floor (frame at 8.5 s) drives a character hanging from a bar (the same
// capture's dangle at 6.5 s as the example). Feet are constrained for the performer and free
// for the character, so the legs follow the example (x = 1) and the arms the performer (x = 0);
// pose repair then puts both hands back on the bar.
#include <gtest/gtest.h>

#include "mocap_data.h"
#include "tandem/anim/body_model.h"
#include "tandem/anim/ik.h"
#include "tandem/anim/kinematics.h"
#include "tandem/anim/sampling.h"
#include "tandem/control/ls_compositor.h"
#include "tandem/io/bvh.h"
#include "tandem/recognition/features.h"

namespace tandem::control {
namespace {

using recognition::Effector;

TEST(LsScenarioTest, StandingPerformerDrivesAHangingCharacter) {
  auto clip =
      io::ReadBvh(testing::MocapDir() / "cmu_01_14_playground_climb_jumpdown_dangle_iclone.bvh");
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  const anim::Motion& motion = clip->motion;
  const anim::Skeleton& sk = motion.skeleton;
  auto track = recognition::ComputeFeatures(motion, {}, "01_14");
  ASSERT_TRUE(track.ok()) << track.error().message();
  const int performer_frame = 255;  // 30 Hz feature frames: standing on the ground
  const int example_frame = 195;    // hanging from the bar, feet free
  const auto free_at = [&](int f, Effector e) {
    return (track->free[f] & recognition::MaskOf(e)) != 0;
  };
  // (the performer's contact states are given, not detected: on this multi-level playground the
  // floor estimate is the lowest ground, and the detector never sees both feet planted)
  ASSERT_TRUE(free_at(example_frame, Effector::kFootLeft));
  ASSERT_TRUE(free_at(example_frame, Effector::kFootRight));

  auto body = anim::BuildBodyModel(sk, anim::ForwardKinematics(sk, motion.frame(0)));
  ASSERT_TRUE(body.ok());
  using anim::Segment;
  const std::vector<int> effectors = {
      body->body(Segment::kHead).joint, body->body(Segment::kHandLeft).joint,
      body->body(Segment::kHandRight).joint, body->body(Segment::kFootLeft).joint,
      body->body(Segment::kFootRight).joint};
  // performer: feet on the floor; character: hands on the bar, feet free
  const std::vector<std::uint8_t> performer = {0, 0, 0, 1, 1};
  const std::vector<std::uint8_t> character = {0, 1, 1, 0, 0};
  const std::vector<double> x = LsWeights(sk, effectors, performer, character);
  const int knee = body->body(Segment::kShankLeft).joint;
  const int elbow = body->body(Segment::kForearmRight).joint;
  EXPECT_EQ(x[knee], 1.0);
  EXPECT_EQ(x[effectors[3]], 1.0);
  EXPECT_EQ(x[elbow], 0.0);

  const double time_of = track->start_time;
  anim::Pose q_rt = anim::SampleMotion(motion, time_of + performer_frame / track->frame_rate);
  const anim::Pose q_exp = anim::SampleMotion(motion, time_of + example_frame / track->frame_rate);
  q_rt.translations[0] = q_exp.translations[0];  // the character hangs where the example does
  const anim::Pose q_hat = ComposeLsPose(q_rt, q_exp, x);
  EXPECT_LT(QuatAngularDistance(q_hat.rotations[knee], q_exp.rotations[knee]), 1e-9);
  EXPECT_LT(QuatAngularDistance(q_hat.rotations[elbow], q_rt.rotations[elbow]), 1e-9);

  // the bar: where the example's hands grip it
  const auto example_w = anim::ForwardKinematics(sk, q_exp);
  const anim::IkTarget grips[] = {{effectors[1], example_w[effectors[1]].translation},
                                  {effectors[2], example_w[effectors[2]].translation}};
  const auto before_w = anim::ForwardKinematics(sk, q_hat);
  const double off_before = (before_w[effectors[2]].translation - grips[1].position_w).norm();
  const anim::IkResult repaired =
      anim::SolveIk(sk, q_hat, grips, {.chain_length = 4, .max_iterations = 100});
  RecordProperty("grip_error_before_m", std::to_string(off_before));
  RecordProperty("grip_error_after_m", std::to_string(repaired.max_error));
  EXPECT_GT(off_before, 0.05);  // the performer's hands are not on the bar
  EXPECT_LT(repaired.max_error, 0.01);
  // the legs still follow the example after repair
  EXPECT_LT(QuatAngularDistance(repaired.pose.rotations[knee], q_exp.rotations[knee]), 1e-9);
}

}  // namespace
}  // namespace tandem::control
