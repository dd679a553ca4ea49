#include "tandem/anim/ik.h"

#include <gtest/gtest.h>

#include "mocap_data.h"
#include "tandem/anim/body_model.h"
#include "tandem/anim/kinematics.h"
#include "tandem/io/bvh.h"

namespace tandem::anim {
namespace {

class IkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto clip = io::ReadBvh(testing::MocapDir() / "bandai2_wave-right-hand_normal_001.bvh");
    ASSERT_TRUE(clip.ok()) << clip.error().message();
    skeleton_ = clip->motion.skeleton;
    pose_ = clip->motion.frame(60);
    reference_ = clip->motion.frame(0);
    auto body = BuildBodyModel(skeleton_, ForwardKinematics(skeleton_, reference_));
    ASSERT_TRUE(body.ok());
    body_ = *body;
    hand_ = body->body(Segment::kHandRight).joint;
    foot_ = body->body(Segment::kFootLeft).joint;
  }
  Vec3 At(const Pose& pose, int joint) const {
    return ForwardKinematics(skeleton_, pose)[joint].translation;
  }
  Skeleton skeleton_;
  Pose pose_;
  Pose reference_;
  BodyModel body_;
  int hand_ = -1;
  int foot_ = -1;
};

TEST_F(IkTest, OptionsValidity) {
  EXPECT_TRUE(IkOptions{}.Validate());
  EXPECT_FALSE(IkOptions{.chain_length = 0}.Validate());
  EXPECT_FALSE(IkOptions{.damping = 0}.Validate());
  EXPECT_FALSE(IkOptions{.pull = -1}.Validate());
  EXPECT_FALSE(IkOptions{.pull = 1.5}.Validate());
  EXPECT_FALSE(IkOptions{.max_deviation = 4}.Validate());
}

TEST_F(IkTest, NoTargetsOrTargetsAlreadyMetLeaveThePose) {
  EXPECT_EQ(SolveIk(skeleton_, pose_, {}).iterations, 0);
  const IkTarget met[] = {{hand_, At(pose_, hand_)}};
  const IkResult r = SolveIk(skeleton_, pose_, met);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_LT(r.max_error, 1e-9);
}

TEST_F(IkTest, HandReachesAGripWithinOneCentimetreAndTheRestStays) {
  // the hand on a bar 12 cm forward-up of where the composed pose put it, the left foot planted
  const Vec3 grip = At(pose_, hand_) + Vec3(0.08, 0.05, 0.07);
  const Vec3 planted = At(pose_, foot_);
  const IkTarget targets[] = {{hand_, grip}, {foot_, planted}};
  const IkResult r = SolveIk(skeleton_, pose_, targets);
  EXPECT_LT(r.max_error, 0.01);
  EXPECT_LT((At(r.pose, hand_) - grip).norm(), 0.01);
  EXPECT_LT((At(r.pose, foot_) - planted).norm(), 1e-3);
  // only the two chains turn (4 joints above each target); the root stays
  EXPECT_TRUE(r.pose.translations[0].isApprox(pose_.translations[0]));
  int changed = 0;
  for (int j = 0; j < skeleton_.num_joints(); ++j) {
    changed += QuatAngularDistance(r.pose.rotations[j], pose_.rotations[j]) > 1e-9;
  }
  EXPECT_GE(changed, 1);
  EXPECT_LE(changed, 8);
}

TEST_F(IkTest, JointLimitBoundsEveryTurn) {
  const Vec3 far = At(pose_, hand_) + Vec3(0.3, -0.2, -0.4);
  const IkTarget targets[] = {{hand_, far}};
  const double limit = 0.2;
  const IkResult r = SolveIk(skeleton_, pose_, targets, {.max_deviation = limit});
  for (int j = 0; j < skeleton_.num_joints(); ++j) {
    EXPECT_LE(QuatAngularDistance(r.pose.rotations[j], pose_.rotations[j]), limit + 1e-9);
  }
  // limited, it cannot reach: the error is reported, not hidden
  EXPECT_GT(r.max_error, 0.05);
}

TEST_F(IkTest, NullSpacePullDoesNotFightTheTargets) {
  const Vec3 grip = At(pose_, hand_) + Vec3(0.05, 0.0, 0.05);
  const IkTarget targets[] = {{hand_, grip}};
  const IkResult loose = SolveIk(skeleton_, pose_, targets, {.pull = 0.0});
  const IkResult pulled = SolveIk(skeleton_, pose_, targets, {.pull = 1.0});
  double turn_loose = 0;
  double turn_pulled = 0;
  for (int j = 0; j < skeleton_.num_joints(); ++j) {
    turn_loose += QuatAngularDistance(loose.pose.rotations[j], pose_.rotations[j]);
    turn_pulled += QuatAngularDistance(pulled.pose.rotations[j], pose_.rotations[j]);
  }
  EXPECT_LT(loose.max_error, 0.01);
  EXPECT_LT(pulled.max_error, 0.01);
  // the pull works in J's null space: the repair is as small as plain DLS's, within 10 %
  EXPECT_LE(turn_pulled, 1.1 * turn_loose);
  EXPECT_LT(pulled.max_error, 1e-3);
}

TEST_F(IkTest, HingeKeepsOnlyTheTurnAboutItsAxisWithinItsRange) {
  // the elbow as the simulated body has it (the body model's hinge axis and range)
  const Body& forearm = body_.body(Segment::kForearmRight);
  const int elbow = forearm.joint;
  std::vector<IkJointLimit> limits(skeleton_.num_joints());
  for (int j = 0; j < skeleton_.num_joints(); ++j) limits[j].reference_l = reference_.rotations[j];
  limits[elbow].hinge = true;
  limits[elbow].hinge_axis = forearm.hinge_axis;
  limits[elbow].hinge_min = forearm.hinge_min;
  limits[elbow].hinge_max = forearm.range;
  // a grip the arm reaches with the elbow bent 0.8 rad about the hinge and the shoulder turned
  Pose bent = pose_;
  bent.rotations[elbow] =
      (reference_.rotations[elbow] * Quat(Eigen::AngleAxisd(0.8, forearm.hinge_axis))).normalized();
  bent.rotations[skeleton_.parents[elbow]] =
      (bent.rotations[skeleton_.parents[elbow]] * Quat(Eigen::AngleAxisd(0.3, Vec3::UnitY())))
          .normalized();
  const IkTarget targets[] = {{hand_, At(bent, hand_), 2}};
  const IkResult r = SolveIk(skeleton_, pose_, targets, {.max_iterations = 100, .limits = limits});
  const Quat relative = reference_.rotations[elbow].conjugate() * r.pose.rotations[elbow];
  // no swing: the rotation's vector part lies along the axis
  EXPECT_LT(relative.vec().cross(forearm.hinge_axis).norm(), 1e-9);
  const double angle = 2.0 * std::atan2(relative.vec().dot(forearm.hinge_axis), relative.w());
  EXPECT_GE(angle, forearm.hinge_min - 1e-9);
  EXPECT_LE(angle, forearm.range + 1e-9);
  // a three-degree shoulder and a hinge still reach it
  EXPECT_LT(r.max_error, 0.005);
}

}  // namespace
}  // namespace tandem::anim
