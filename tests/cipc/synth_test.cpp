// Interaction planning (Eq. 7) on the take-10 salsa pair, and why the CIPC simulates the linear
// pendulum model (docs/cipc.md, "Synthesis").
#include "tandem/cipc/synth.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mocap_data.h"
#include "tandem/io/bvh.h"

namespace tandem::cipc {
namespace {

PairCapture LoadPair() {
  auto a = io::ReadBvh(testing::MocapDir() / "cmu_60_10_salsa_take10_personA_scaled.bvh");
  auto b = io::ReadBvh(testing::MocapDir() / "cmu_61_10_salsa_take10_personB_scaled.bvh");
  EXPECT_TRUE(a.ok() && b.ok());
  auto capture = ExtractPairCapture(a->motion, "A", b->motion, "B");
  EXPECT_TRUE(capture.ok()) << capture.error().message();
  return *capture;
}

// One fit of the take-10 pair, shared by the tests below.
class SynthTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    capture_ = new PairCapture(LoadPair());
    auto model = MakeCipcModel(DefaultCipcSpec(*capture_));
    ASSERT_TRUE(model.ok()) << model.error().message();
    auto fit = FitCipc(*capture_, *model);
    ASSERT_TRUE(fit.ok()) << fit.error().message();
    fit_ = new CipcFit(*fit);
    reference_ = new CipcReference(MakeCipcReference(*capture_, *fit_));
  }
  static void TearDownTestSuite() {
    delete reference_;
    delete fit_;
    delete capture_;
  }
  static inline PairCapture* capture_ = nullptr;
  static inline CipcFit* fit_ = nullptr;
  static inline CipcReference* reference_ = nullptr;
};

TEST_F(SynthTest, NoEditsReplayTheReferenceTrajectory) {
  auto plan = PlanInteraction(*reference_, {.online_optimization = false});
  ASSERT_TRUE(plan.ok()) << plan.error().message();
  ASSERT_EQ(plan->frames.size(), fit_->states.size());
  for (std::size_t k = 0; k < fit_->states.size(); k += 97) {
    for (int c = 0; c < 2; ++c) {
      // the fit interpolates its keyframes by its own index arithmetic: equal to rounding
      EXPECT_LT((plan->frames[k].com[c] - fit_->pendulum_com[c][k]).norm(), 1e-9) << "frame " << k;
    }
  }
  // the reference distance follows the captured one within the fit's COM errors
  EXPECT_LT(plan->distance_rms_m, fit_->com_rms_m[0] + fit_->com_rms_m[1]);
  for (const PlannedFrame& f : plan->frames) EXPECT_EQ(f.adjustment, 0.0);
}

// The abandoned draft's failure: on the exact pendulum a 5 cm edit of d̂ made a pendulum fall
// (lean past 1 rad) 6.6 s into the take, because the fitted reference leans up to 0.5 rad where
// the LQR, designed on the linearization, has little margin on the exact plant. On the linear
// model the balance loop is the closed loop the Riccati solve guarantees, at any lean.
TEST_F(SynthTest, EditsThatToppleTheExactPendulumKeepTheLinearOneUp) {
  CipcSpec spec = DefaultCipcSpec(*capture_);
  spec.dynamics = PendulumDynamics::kExact;
  auto exact_model = MakeCipcModel(spec);
  ASSERT_TRUE(exact_model.ok());
  auto exact_fit = FitCipc(*capture_, *exact_model);
  ASSERT_TRUE(exact_fit.ok()) << exact_fit.error().message();
  const CipcReference exact = MakeCipcReference(*capture_, *exact_fit);
  auto toppled = PlanInteraction(exact, {.distance_offset = 0.05, .online_optimization = false});
  ASSERT_FALSE(toppled.ok());
  EXPECT_NE(toppled.error().why.find("fell over"), std::string::npos);
  EXPECT_NE(toppled.error().where.find(" s)"), std::string::npos) << toppled.error().where;

  for (const double d : {0.05, -0.05, 0.2}) {
    auto plan = PlanInteraction(*reference_, {.distance_offset = d, .online_optimization = false});
    ASSERT_TRUE(plan.ok());
    EXPECT_LT(plan->max_lean_rad, 1.0) << "D = " << d;
  }
}

// Issue 6 acceptance on this pair: with D = 0.2 m and W = 0.3 rad/s, the distance RMS to the
// captured + offset distance is <= 5 cm with the online optimization and clearly lower without.
TEST_F(SynthTest, OnlineOptimizationKeepsTheEditedDistance) {
  const PlannerOptions edit{.distance_offset = 0.2, .turn_offset = 0.3};
  auto with = PlanInteraction(*reference_, edit);
  PlannerOptions off = edit;
  off.online_optimization = false;
  auto without = PlanInteraction(*reference_, off);
  ASSERT_TRUE(with.ok() && without.ok());
  EXPECT_LE(with->distance_rms_m, 0.05);
  EXPECT_LT(with->distance_rms_m, 0.6 * without->distance_rms_m);
  // the target is the captured distance plus D
  EXPECT_NEAR(with->frames[500].desired_distance, reference_->captured_distance[500] + 0.2, 1e-12);
  double largest = 0;
  for (const PlannedFrame& f : with->frames) largest = std::max(largest, std::abs(f.adjustment));
  EXPECT_GT(largest, 0.01);
  EXPECT_LE(largest, edit.max_adjustment);
}

TEST_F(SynthTest, TurnOffsetIsAddedToTheMagnitudeAtEachKeyframe) {
  auto planner =
      InteractionPlanner::Create(*reference_, {.turn_offset = 0.4, .online_optimization = false});
  ASSERT_TRUE(planner.ok());
  // halfway between two keyframes, the parameters are the mean of the two edited keyframes
  const double dt = 1.0 / reference_->frame_rate;
  const int frame = static_cast<int>(std::lround(1.1 / dt));
  for (int k = 0; k < frame; ++k) planner->Step();
  const PlannedFrame& f = planner->Step();  // the step from `frame` used the parameters at it
  const auto at = SampleKeyframes(reference_->keyframes, frame * dt);
  const CipcKeyframe* a = nullptr;
  const CipcKeyframe* b = nullptr;
  for (std::size_t j = 0; j + 1 < reference_->keyframes.size(); ++j) {
    if (reference_->keyframes[j].time <= frame * dt &&
        frame * dt < reference_->keyframes[j + 1].time) {
      a = &reference_->keyframes[j];
      b = &reference_->keyframes[j + 1];
    }
  }
  ASSERT_TRUE(a && b);
  const double w = (frame * dt - a->time) / (b->time - a->time);
  for (int c = 0; c < 2; ++c) {
    const double ea = a->params[c].desired_angular_velocity;
    const double eb = b->params[c].desired_angular_velocity;
    const double edited =
        (1 - w) * (ea + (ea >= 0 ? 0.4 : -0.4)) + w * (eb + (eb >= 0 ? 0.4 : -0.4));
    EXPECT_NEAR(f.params[c].desired_angular_velocity, edited, 1e-9);
    EXPECT_NEAR(f.params[c].desired_distance, at[c].desired_distance, 1e-12);
  }
}

TEST_F(SynthTest, StepperFollowsTheBatchAndTakesNewOffsets) {
  const PlannerOptions edit{.distance_offset = 0.1};
  auto batch = PlanInteraction(*reference_, edit);
  auto live = InteractionPlanner::Create(*reference_, edit);
  ASSERT_TRUE(batch.ok() && live.ok());
  for (int k = 1; k <= 240; ++k) {
    const PlannedFrame& f = live->Step();
    ASSERT_EQ(f.frame, k);
    EXPECT_EQ(f.com[0], batch->frames[k].com[0]);
    EXPECT_EQ(f.adjustment, batch->frames[k].adjustment);
  }
  live->SetOffsets(0.3, 0.0);
  EXPECT_NEAR(live->current().desired_distance, reference_->captured_distance[240] + 0.3, 1e-12);
  // a second later the pair has opened up towards the new target
  for (int k = 0; k < 120; ++k) live->Step();
  const PlannedFrame& f = live->current();
  EXPECT_LT(std::abs(f.distance - f.desired_distance),
            std::abs(batch->frames[360].distance - f.desired_distance));
  // past the capture's end the planner keeps going on the held keyframe and distance
  for (int k = f.frame; k < reference_->num_frames() + 60; ++k) live->Step();
  EXPECT_TRUE(std::isfinite(live->current().distance));
}

TEST_F(SynthTest, RefusesBadOptionsAndReferences) {
  const auto where = [](const Result<InteractionPlanner>& r) {
    return r.ok() ? std::string("(ok)") : r.error().where;
  };
  EXPECT_EQ(where(InteractionPlanner::Create(*reference_, {.horizon = 0})), "horizon");
  EXPECT_EQ(where(InteractionPlanner::Create(*reference_, {.regularization = -1})),
            "regularization");
  EXPECT_EQ(where(InteractionPlanner::Create(*reference_, {.max_adjustment = NAN})),
            "max_adjustment");
  EXPECT_EQ(where(InteractionPlanner::Create(*reference_, {.distance_offset = INFINITY})),
            "distance_offset");
  CipcReference empty = *reference_;
  empty.keyframes.clear();
  EXPECT_EQ(where(InteractionPlanner::Create(empty, {})), "reference");
  CipcReference unordered = *reference_;
  unordered.keyframes[3].time = unordered.keyframes[2].time;
  EXPECT_EQ(where(InteractionPlanner::Create(unordered, {})), "keyframe 3");
  CipcReference short_one = *reference_;
  short_one.captured_distance.resize(1);
  EXPECT_EQ(where(InteractionPlanner::Create(short_one, {})), "reference");
}

}  // namespace
}  // namespace tandem::cipc
