// The LS policy over time (control/ls_policy.h) and the retargeting it relies on
// (anim/retarget.h): a Bandai performer standing and waving drives a character whose example is
// the CMU 01_14 dangle (iClone rig), retargeted onto the performer's skeleton and hung from a bar.
#include "tandem/control/ls_policy.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mocap_data.h"
#include "tandem/anim/body_model.h"
#include "tandem/anim/kinematics.h"
#include "tandem/anim/retarget.h"
#include "tandem/anim/sampling.h"
#include "tandem/io/bvh.h"

namespace tandem::control {
namespace {

using anim::Segment;

Vec3 AxisW(const anim::Body& body, const Transform& frame_w) {
  return (frame_w.rotation * (body.capsule_to - body.capsule_from)).normalized();
}

class LsPolicyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto performer = io::ReadBvh(testing::MocapDir() / "bandai2_wave-right-hand_normal_001.bvh");
    ASSERT_TRUE(performer.ok()) << performer.error().message();
    auto example =
        io::ReadBvh(testing::MocapDir() / "cmu_01_14_playground_climb_jumpdown_dangle_iclone.bvh");
    ASSERT_TRUE(example.ok()) << example.error().message();
    performer_ = new anim::Motion(std::move(performer->motion));
    source_ = new anim::Motion(anim::ExtractRange(example->motion, 5.9, 7.1));  // the dangle
    const anim::Skeleton& sk = performer_->skeleton;
    auto body = anim::BuildBodyModel(sk, anim::ForwardKinematics(sk, performer_->frame(0)));
    ASSERT_TRUE(body.ok()) << body.error().message();
    body_ = new anim::BodyModel(std::move(*body));
    auto source_body = anim::BuildBodyModel(
        example->motion.skeleton,
        anim::ForwardKinematics(example->motion.skeleton, example->motion.frame(0)));
    ASSERT_TRUE(source_body.ok()) << source_body.error().message();
    source_body_ = new anim::BodyModel(std::move(*source_body));
  }
  static void TearDownTestSuite() {
    delete performer_;
    delete source_;
    delete body_;
    delete source_body_;
  }

  LsPolicySpec Spec() const {
    LsPolicySpec spec;
    spec.body = *body_;
    spec.skeleton = performer_->skeleton;
    spec.reference = performer_->frame(0);
    spec.example =
        anim::RetargetMotion(*source_, *source_body_, spec.skeleton, spec.body, spec.reference);
    // the performer stands on both feet (given: the shared take's floor is not at z = 0)
    spec.performer_constrained = std::vector<std::uint8_t>{0, 0, 0, 1, 1};
    spec.constraints.push_back({.effector = Segment::kHandLeft,
                                .start = 0,
                                .end = spec.example.duration(),
                                .target_w = Vec3(0.2, 0.1, 2.3)});
    return spec;
  }

  static anim::Motion* performer_;
  static anim::Motion* source_;
  static anim::BodyModel* body_;
  static anim::BodyModel* source_body_;
};

anim::Motion* LsPolicyTest::performer_ = nullptr;
anim::Motion* LsPolicyTest::source_ = nullptr;
anim::BodyModel* LsPolicyTest::body_ = nullptr;
anim::BodyModel* LsPolicyTest::source_body_ = nullptr;

TEST_F(LsPolicyTest, RetargetedLimbsPointWhereTheSourceLimbsPoint) {
  const LsPolicySpec spec = Spec();
  double worst = 0;  // [rad]
  for (int f = 0; f < source_->num_frames; f += 9) {
    const auto source_w = anim::ForwardKinematics(source_->skeleton, source_->frame(f));
    const auto target_w = anim::ForwardKinematics(spec.skeleton, spec.example.frame(f));
    for (Segment s : {Segment::kThighLeft, Segment::kShankRight, Segment::kUpperArmLeft,
                      Segment::kForearmRight}) {
      const anim::Body& a = source_body_->body(s);
      const anim::Body& b = body_->body(s);
      const double angle = std::acos(
          std::clamp(AxisW(a, source_w[a.joint]).dot(AxisW(b, target_w[b.joint])), -1.0, 1.0));
      worst = std::max(worst, angle);
    }
  }
  RecordProperty("worst_limb_direction_deg", std::to_string(worst * 180 / kPi));
  EXPECT_LT(worst, 5 * kPi / 180);
}

TEST_F(LsPolicyTest, LegsFollowTheExampleArmsThePerformerGripOnTheBar) {
  LsPolicySpec spec = Spec();
  spec.jump_halflife = 0;  // q_exp as sampled, also right after the example loops
  auto policy = LsPolicy::Create(spec);
  ASSERT_TRUE(policy.ok()) << policy.error().message();
  std::vector<LsFrame> frames;
  const anim::Motion out = ApplyLsPolicy(*policy, *performer_, &frames);
  ASSERT_EQ(out.num_frames, performer_->num_frames);
  const anim::Skeleton& sk = performer_->skeleton;
  const int knee = body_->body(Segment::kShankLeft).joint;
  const int elbow_l = body_->body(Segment::kForearmLeft).joint;
  const int elbow_r = body_->body(Segment::kForearmRight).joint;
  const int hand = body_->body(Segment::kHandLeft).joint;
  const anim::Body& forearm = body_->body(Segment::kForearmLeft);
  double worst_grip = 0, worst_before = 0, worst_swing = 0;
  for (int f = 0; f < out.num_frames; ++f) {
    const LsFrame& lf = frames[f];
    EXPECT_EQ(lf.x[knee], 1.0) << f;
    EXPECT_EQ(lf.x[elbow_r], 0.0) << f;
    ASSERT_EQ(lf.targets.size(), 1u);
    const anim::Pose pose = out.frame(f);
    const Vec3 at = anim::ForwardKinematics(sk, pose)[hand].translation;
    worst_grip = std::max(worst_grip, (at - Vec3(0.2, 0.1, 2.3)).norm());
    worst_before = std::max(worst_before, lf.error_before);
    // the repaired elbow turns only about the simulated hinge's axis
    const Quat relative =
        performer_->frame(0).rotations[elbow_l].conjugate() * pose.rotations[elbow_l];
    worst_swing = std::max(worst_swing, relative.vec().cross(forearm.hinge_axis).norm());
  }
  RecordProperty("grip_error_before_max_m", std::to_string(worst_before));
  RecordProperty("grip_error_max_m", std::to_string(worst_grip));
  EXPECT_GT(worst_before, 0.3);  // the performer's hand is nowhere near the bar
  EXPECT_LT(worst_grip, 0.01);   // issue 5: within 1 cm after repair
  EXPECT_LT(worst_swing, 1e-6);
  // the legs are the example's (x = 1): the knee as it bends in the example
  const anim::Pose q_exp = anim::SampleMotion(policy->spec().example, frames[40].example_time);
  EXPECT_LT(QuatAngularDistance(out.frame(40).rotations[knee], q_exp.rotations[knee]), 1e-6);
}

TEST_F(LsPolicyTest, ResetForgetsThePreviousPerformer) {
  auto policy = LsPolicy::Create(Spec());
  ASSERT_TRUE(policy.ok());
  const anim::Pose first = policy->Apply(performer_->frame(0), 0.0, 0.0);
  for (int f = 1; f < 30; ++f) policy->Apply(performer_->frame(f), f / 30.0, 1 / 30.0);
  policy->Reset();
  const anim::Pose again = policy->Apply(performer_->frame(0), 0.0, 0.0);
  for (int j = 0; j < performer_->num_joints(); ++j) {
    EXPECT_LT(QuatAngularDistance(first.rotations[j], again.rotations[j]), 1e-9) << j;
  }
}

// Issue 5: the caller (a recognizer's phase tracker) gives the example time; without it the
// example runs on its own clock as before.
TEST_F(LsPolicyTest, TheCallerCanGiveTheExampleTime) {
  LsPolicySpec spec = Spec();
  spec.jump_halflife = 0;  // q_exp as sampled at the given time, also where that time jumps
  auto own = LsPolicy::Create(spec);
  auto given = LsPolicy::Create(spec);
  ASSERT_TRUE(own.ok() && given.ok());
  const int n = 40;
  anim::Motion performer = anim::ExtractRange(*performer_, 0, (n - 1) / performer_->frame_rate);
  ASSERT_EQ(performer.num_frames, n);
  // the example's own clock, given explicitly, is the old behaviour bit for bit
  std::vector<double> clock(n);
  for (int f = 0; f < n; ++f) clock[f] = f / performer.frame_rate;
  const anim::Motion a = ApplyLsPolicy(*own, performer);
  const anim::Motion b = ApplyLsPolicy(*given, performer, nullptr, clock);
  EXPECT_EQ(a.rotations, b.rotations);
  EXPECT_EQ(a.translations, b.translations);
  // a performance that holds the example at 0.3 s, then runs it backwards
  const double d = given->spec().example.duration();
  std::vector<double> held(n);
  for (int f = 0; f < n; ++f) held[f] = f < 20 ? 0.3 : 0.3 + d - (f - 20) * 0.02;
  std::vector<LsFrame> frames;
  const anim::Motion out = ApplyLsPolicy(*given, performer, &frames, held);
  const int knee = body_->body(Segment::kShankLeft).joint;  // x = 1: the example's
  for (int f = 0; f < n; ++f) {
    // past the end the example loops, as its own clock does
    const double expected = f < 20 ? 0.3 : std::fmod(held[f], d);
    EXPECT_NEAR(frames[f].example_time, expected, 1e-12) << f;
    const anim::Pose q_exp = anim::SampleMotion(given->spec().example, expected);
    EXPECT_LT(QuatAngularDistance(out.frame(f).rotations[knee], q_exp.rotations[knee]), 1e-6) << f;
  }
  // one frame at a time
  given->Reset();
  given->ApplyAtExampleTime(performer.frame(0), 0.55, 0.0, 0.0);
  EXPECT_EQ(given->last().example_time, 0.55);
}

// When q_exp's time jumps (a recognizer's clock locking on, the example looping), q_exp goes
// from where it was to the new pose with jump_halflife instead of in one frame, and is the
// example's own pose again a few halflives later.
TEST_F(LsPolicyTest, AJumpOfTheExampleTimeDoesNotPop) {
  const int n = 40;
  anim::Motion performer = anim::ExtractRange(*performer_, 0, (n - 1) / performer_->frame_rate);
  const int knee = body_->body(Segment::kShankLeft).joint;  // x = 1: the example's
  // the example held at 0.3 s, then from frame 10 on at its middle, as a clock locking on does
  const double duration = Spec().example.duration();
  const double middle = 0.5 * duration;
  std::vector<double> times(n);  // (held at the end rather than looping: one jump only)
  for (int f = 0; f < n; ++f) {
    times[f] = f < 10 ? 0.3 : std::min(middle + (f - 10) / 30.0, duration - 0.1);
  }
  const anim::Pose before = anim::SampleMotion(Spec().example, 0.3);
  const anim::Pose after = anim::SampleMotion(Spec().example, middle);
  const double jump = QuatAngularDistance(before.rotations[knee], after.rotations[knee]);
  ASSERT_GT(jump, 0.2) << "the test needs a visible jump of the knee";
  for (double halflife : {0.0, 0.1}) {
    LsPolicySpec spec = Spec();
    spec.jump_halflife = halflife;
    auto policy = LsPolicy::Create(spec);
    ASSERT_TRUE(policy.ok());
    const anim::Motion out = ApplyLsPolicy(*policy, performer, nullptr, times);
    double largest_step = 0;
    for (int f = 1; f < n; ++f) {
      largest_step = std::max(largest_step, QuatAngularDistance(out.frame(f - 1).rotations[knee],
                                                                out.frame(f).rotations[knee]));
    }
    const anim::Pose late = anim::SampleMotion(spec.example, policy->last().example_time);
    const double left = QuatAngularDistance(out.frame(n - 1).rotations[knee], late.rotations[knee]);
    RecordProperty("largest_knee_step_rad_h" + std::to_string(static_cast<int>(halflife * 100)),
                   std::to_string(largest_step));
    if (halflife == 0) {
      EXPECT_NEAR(largest_step, jump, 0.05);  // the whole jump in one frame
      EXPECT_LT(left, 1e-6);
    } else {
      // a 0.1 s halflife takes 1 - 2^(-1/3) = 21 % of the offset per 30 Hz frame
      EXPECT_LT(largest_step, 0.4 * jump);
      EXPECT_LT(left, 0.02 * jump);  // 1 s later: 2^-10 of it left, plus the IK's share
    }
  }
}

// The character's grip on a hand (LsPolicySpec::holds, on scene time) gates the example's
// constraint on that hand, which is on the example's clock: the hand lets go of the bar at 1.5 s
// of scene time and is free (no repair target: it goes where the composed pose puts it, away
// from the bar), then takes hold again at 3 s. The scene runs 0.5 s ahead of the frames' own
// time and the example (1.2 s long) loops back into the constraint's window while the hand is
// let go: neither brings the constraint back.
TEST_F(LsPolicyTest, AHandThatLetsGoOfItsGripIsFreeUntilItTakesHoldAgain) {
  LsPolicySpec spec = Spec();
  spec.holds = {{.effector = Segment::kHandLeft, .start = 0, .end = 1.5},
                {.effector = Segment::kHandLeft, .start = 3.0},
                // a hold on another hand: no business of the left hand's constraint
                {.effector = Segment::kHandRight, .start = 10, .end = 11}};
  auto policy = LsPolicy::Create(spec);
  ASSERT_TRUE(policy.ok()) << policy.error().message();
  const int n = performer_->num_frames;
  ASSERT_GT(n / performer_->frame_rate + 0.5, 3.5) << "the take must reach the second hold";
  std::vector<double> scene(n);
  for (int f = 0; f < n; ++f) scene[f] = f / performer_->frame_rate + 0.5;
  std::vector<LsFrame> frames;
  const anim::Motion out = ApplyLsPolicy(*policy, *performer_, &frames, {}, scene);
  const std::size_t e = 1;  // hand_l in the default effectors
  ASSERT_EQ(policy->spec().effectors[e], Segment::kHandLeft);
  const anim::Skeleton& sk = performer_->skeleton;
  const int hand = body_->body(Segment::kHandLeft).joint;
  const Vec3 bar(0.2, 0.1, 2.3);
  double held_worst = 0, free_nearest = 1e9;
  int held = 0, free = 0;
  for (int f = 0; f < n; ++f) {
    const double at = (anim::ForwardKinematics(sk, out.frame(f))[hand].translation - bar).norm();
    if (scene[f] < 1.5 || scene[f] >= 3.0) {
      ++held;
      ASSERT_EQ(frames[f].targets.size(), 1u) << f;
      EXPECT_EQ(frames[f].character[e], 1) << f;
      held_worst = std::max(held_worst, at);
    } else {
      ++free;
      EXPECT_TRUE(frames[f].targets.empty()) << f;
      EXPECT_EQ(frames[f].character[e], 0) << f;
      free_nearest = std::min(free_nearest, at);
    }
  }
  RecordProperty("held_grip_error_max_m", std::to_string(held_worst));
  RecordProperty("free_hand_from_bar_min_m", std::to_string(free_nearest));
  EXPECT_GT(free, 30);
  EXPECT_GT(held, 30);
  EXPECT_LT(held_worst, 0.01);   // on the bar while it holds, before and after
  EXPECT_GT(free_nearest, 0.3);  // let go, the hand is nowhere near it
}

// What the simulated character touches is constrained for it (paper 1, section 3: S_c^vc): the
// hanging character's left foot lands (touching over 1.0-1.5 s) where the performer stands, so x
// on that leg goes from 1 to 0 with touch_halflife, the leg follows the performer, and so does
// q^'s root (root_example 0); when the foot leaves, both go back with the halflife. The right
// foot, still in the air, keeps x = 1. A touching hand, which the performer does not have
// constrained, changes nothing (x stays 0), and a touch gives no repair target.
TEST_F(LsPolicyTest, AnEffectorTheCharacterTouchesWithIsConstrainedForIt) {
  auto policy = LsPolicy::Create(Spec());
  ASSERT_TRUE(policy.ok()) << policy.error().message();
  const LsPolicySpec& spec = policy->spec();
  ASSERT_EQ(spec.effectors[2], Segment::kHandRight);
  ASSERT_EQ(spec.effectors[3], Segment::kFootLeft);
  ASSERT_LT(spec.touch_halflife, spec.halflife);
  const int knee_l = body_->body(Segment::kShankLeft).joint;
  const int knee_r = body_->body(Segment::kShankRight).joint;
  const int elbow_r = body_->body(Segment::kForearmRight).joint;
  const double rate = performer_->frame_rate;
  const std::vector<std::uint8_t> landed = {0, 0, 1, 1, 0};  // hand_r and foot_l touch
  const int n = std::min(performer_->num_frames, static_cast<int>(2.5 * rate));
  ASSERT_GT(n / rate, 2.0);
  double expected = 1, lowest = 1, lowest_root = 1;  // x at the knee as the filter moves it
  for (int f = 0; f < n; ++f) {
    const double t = f / rate, dt = f > 0 ? 1 / rate : 0;
    const bool touching = t >= 1.0 && t < 1.5;
    policy->Apply(
        performer_->frame(f), t, dt,
        touching ? std::span<const std::uint8_t>(landed) : std::span<const std::uint8_t>());
    const LsFrame& lf = policy->last();
    ASSERT_EQ(lf.touching.size(), spec.effectors.size());
    EXPECT_EQ(lf.touching[3], touching ? 1 : 0) << t;
    EXPECT_EQ(lf.character[3], touching ? 1 : 0) << t;
    EXPECT_EQ(lf.character[2], touching ? 1 : 0) << t;
    EXPECT_EQ(lf.character[1], 1) << t;  // the grip's constraint, as before
    EXPECT_EQ(lf.targets.size(), 1u) << t;
    EXPECT_EQ(lf.x[knee_r], 1.0) << t;
    EXPECT_EQ(lf.x[elbow_r], 0.0) << t;
    const double goal = touching ? 0.0 : 1.0;
    const double halflife = touching ? spec.touch_halflife : spec.halflife;
    expected += (1 - std::exp2(-dt / halflife)) * (goal - expected);
    EXPECT_NEAR(lf.x[knee_l], expected, 1e-9) << t;
    EXPECT_NEAR(lf.root_example, expected, 1e-9) << t;
    lowest = std::min(lowest, lf.x[knee_l]);
    lowest_root = std::min(lowest_root, lf.root_example);
  }
  RecordProperty("landed_knee_x_min", std::to_string(lowest));
  EXPECT_LT(lowest, 1e-3);
  EXPECT_LT(lowest_root, 1e-3);
  EXPECT_GT(policy->last().x[knee_l], 0.95);  // 1 s after the foot left

  // the first frame already touching: x starts at its target, 0 on the landed leg
  policy->Reset();
  policy->Apply(performer_->frame(0), 0, 0, landed);
  EXPECT_EQ(policy->last().x[knee_l], 0.0);
  EXPECT_EQ(policy->last().x[knee_r], 1.0);
  EXPECT_EQ(policy->last().root_example, 0.0);
}

TEST_F(LsPolicyTest, BadSpecsAreRefusedWithTheReason) {
  LsPolicySpec spec = Spec();
  spec.constraints[0].effector = Segment::kThorax;
  auto bad = LsPolicy::Create(spec);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().why.find("not one of the policy's effectors"), std::string::npos)
      << bad.error().message();

  spec = Spec();
  spec.example = *source_;  // still on the iClone skeleton
  bad = LsPolicy::Create(spec);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().why.find("character's skeleton"), std::string::npos)
      << bad.error().message();

  spec = Spec();
  spec.performer_constrained = std::vector<std::uint8_t>{1, 1};
  EXPECT_FALSE(LsPolicy::Create(spec).ok());

  spec = Spec();
  spec.holds = {{.effector = Segment::kHandLeft, .start = 2, .end = 1}};
  bad = LsPolicy::Create(spec);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().where, "hold") << bad.error().message();
}

}  // namespace
}  // namespace tandem::control
