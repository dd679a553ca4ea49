// The example clock (recognition/example_clock.h): synthetic recognitions for each branch of its
// rule, then the whole glue (FeatureStream -> Recognizer -> ExampleClock) on a shared Bandai
// take replayed at other tempos.
#include "tandem/recognition/example_clock.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "error_spread.h"
#include "mocap_data.h"
#include "tandem/anim/sampling.h"
#include "tandem/io/bvh.h"

namespace tandem::recognition {
namespace {

constexpr double kDt = 1.0 / 30;

// An action whose example frames 0..n-1 are at 1.0 + i / 30 s of its clip.
ActionModel Action(int frames = 91) {
  ActionModel a;
  a.name = "act";
  a.source_frames = frames;
  a.start_time = 1.0;
  a.frame_rate = 30;
  return a;
}

Recognition Seen(int frame) {
  return Recognition{.action = 0, .confidence = 0.5, .example_frame = frame};
}

TEST(ExampleClockTest, OptionsValidity) {
  EXPECT_TRUE(ExampleClockOptions{}.Validate());
  EXPECT_FALSE(ExampleClockOptions{.gain = 0}.Validate());
  EXPECT_FALSE((ExampleClockOptions{.min_rate = 2, .max_rate = 1}.Validate()));
  EXPECT_FALSE(ExampleClockOptions{.relock_frames = 0}.Validate());
  EXPECT_FALSE(ExampleClockOptions{.fallback_rate = -1}.Validate());
}

TEST(ExampleClockTest, BeforeAnyRecognitionTheExampleRunsOnItsOwnClock) {
  ExampleClock clock(Action(), 0, {}, 0.5);
  for (int f = 0; f <= 30; ++f)
    EXPECT_NEAR(clock.Update(Recognition{}, f * kDt), 0.5 + f * kDt, 1e-12);
  EXPECT_FALSE(clock.following());
  ExampleClock hold(Action(), 0, {.fallback_rate = 0}, 0.5);
  for (int f = 0; f <= 30; ++f) EXPECT_EQ(hold.Update(Recognition{}, f * kDt), 0.5);
  // another action recognized is not this one
  EXPECT_EQ(hold.Update(Recognition{.action = 1, .example_frame = 40}, 1.1), 0.5);
}

TEST(ExampleClockTest, OnsetLocksOnThenTheTempoIsLearnt) {
  ExampleClock clock(Action(), 0, {.min_votes = 1}, 0.0);
  clock.Update(Recognition{}, 0.0);
  // the performer is at example frame 20 and performs at half the example's tempo
  EXPECT_NEAR(clock.Update(Seen(20), kDt), 1.0 + 20 / 30.0, 1e-12);
  EXPECT_TRUE(clock.following());
  double time = 0;
  for (int f = 2; f <= 60; ++f) time = clock.Update(Seen(20 + f / 2), f * kDt);
  EXPECT_NEAR(clock.rate(), 0.5, 0.1);
  EXPECT_NEAR(time, 1.0 + 50 / 30.0, 0.05);
  // between feature frames the clock advances at the tempo
  EXPECT_NEAR(clock.TimeAt(60 * kDt + 0.01), time + clock.rate() * 0.01, 1e-12);
}

TEST(ExampleClockTest, JitterBetweenNearFramesDoesNotRunTheClockBackwards) {
  ExampleClock clock(Action(), 0, {}, 0.0);
  // the match alternates 6 frames (0.2 s) back and forth around the true frame f
  double worst_back = 0, previous = -1;
  for (int f = 0; f < 80; ++f) {
    const double time = clock.Update(Seen(f + (f % 2 ? 6 : -6) * (f > 0)), f * kDt);
    if (previous >= 0) worst_back = std::max(worst_back, previous - time);
    previous = time;
  }
  EXPECT_LE(worst_back, ExampleClockOptions{}.max_backward + 1e-12);
  EXPECT_NEAR(clock.rate(), 1.0, 0.15);
}

TEST(ExampleClockTest, AFarMatchIsIgnoredUnlessItPersists) {
  const ExampleClockOptions options;
  ExampleClock clock(Action(), 0, options, 0.0);
  for (int f = 0; f <= 30; ++f) clock.Update(Seen(f), f * kDt);
  const double before = clock.time();
  // one match in another part of the example (a raise looks like the lowering after it)
  EXPECT_NEAR(clock.Update(Seen(85), 31 * kDt), before + kDt, 0.01);
  // the performer started over and holds still at frame 2: once most of the window says so,
  // and then for relock_frames frames, the clock is back there
  double time = 0;
  for (int f = 32; f < 52; ++f) time = clock.Update(Seen(2), f * kDt);
  EXPECT_LT(time, 1.0 + 2 / 30.0 + 0.3);
}

TEST(ExampleClockTest, LockingOnNeedsVotesAndTheMedianOutvotesLookalikes) {
  ExampleClock clock(Action(), 0, {}, 0.0);
  // recognized from frame 10 on; every third match is in the wrong part of the example
  const auto match = [](int f) { return f % 3 == 0 ? 80 - f : f; };
  clock.Update(Recognition{}, 0.0);
  EXPECT_NEAR(clock.Update(Seen(match(1)), kDt), 2 * kDt - kDt, 1e-12);  // one vote: fallback
  EXPECT_FALSE(clock.following());
  clock.Update(Seen(match(2)), 2 * kDt);
  double worst = 0;
  for (int f = 3; f < 60; ++f) {
    const double time = clock.Update(Seen(match(f)), f * kDt);
    EXPECT_TRUE(clock.following());
    worst = std::max(worst, std::abs(time - (1.0 + f / 30.0)));
  }
  EXPECT_LT(worst, 0.1);
}

TEST(ExampleClockTest, NotRecognizedCoastsAtTheTempoThenFallsBack) {
  const ExampleClockOptions options{.coast = 0.5, .fallback_rate = 1.0};
  ExampleClock clock(Action(300), 0, options, 0.0);
  for (int f = 0; f <= 60; ++f) clock.Update(Seen(2 * f), f * kDt);  // tempo 2
  ASSERT_GT(clock.rate(), 1.8);
  const double rate = clock.rate();
  const double at = clock.time();
  // a 1.5 s stretch without the action: 0.5 s at the tempo, then the example's own rate
  double time = 0;
  for (int f = 61; f <= 105; ++f) time = clock.Update(Recognition{}, f * kDt);
  EXPECT_FALSE(clock.following());
  EXPECT_NEAR(time, at + rate * 0.5 + 1.0 * 1.0, 1e-9);
  // hold instead
  ExampleClock held(Action(300), 0, {.coast = 0, .fallback_rate = 0}, 0.0);
  for (int f = 0; f <= 60; ++f) held.Update(Seen(2 * f), f * kDt);
  const double stop = held.time();
  for (int f = 61; f <= 105; ++f) EXPECT_EQ(held.Update(Recognition{}, f * kDt), stop);
}

TEST(ExampleClockTest, StaysInsideTheAction) {
  ExampleClock clock(Action(31), 0, {}, 0.0);  // frames 1.0 .. 2.0 s
  double time = 0;
  for (int f = 0; f < 60; ++f) time = clock.Update(Seen(std::min(f, 30)), f * kDt);
  EXPECT_LE(time, 2.0);
  EXPECT_LE(clock.TimeAt(10.0), 2.0);
}

// Issue 5, on real data: the example itself performed at 0.7x and 1.4x its tempo (the BVH
// motion resampled in time), streamed pose by pose through the glue. While the action is
// recognized the clock must track where the performance is in the example.
class PhaseFollowerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto read = io::ReadBvh(testing::MocapDir() / "bandai2_raise-up-right-hand_normal_001.bvh");
    ASSERT_TRUE(read.ok()) << read.error().message();
    clip_ = new anim::Motion(std::move(read->motion));
    auto track = ComputeFeatures(*clip_, {}, "raise");
    ASSERT_TRUE(track.ok()) << track.error().message();
    const auto [first, last] = ActiveRange(*track);
    const std::vector<ActionExample> examples = {{"raise", *track, first, last}};
    auto model = TrainRecognizer(examples, {}, {}, {});
    ASSERT_TRUE(model.ok()) << model.error().message();
    model_ = new RecognizerModel(std::move(*model));
  }
  static void TearDownTestSuite() {
    delete clip_;
    delete model_;
  }

  struct Figures {
    double median = 0, p90 = 0, worst = 0;  // [s] |clock - truth| over followed frames
    double followed = 0;                    // share of the action part's frames followed
  };

  // The clip after its leading pose, performed at `tempo` (performance time s is clip time
  // lead + tempo s), streamed at the capture's rate.
  static Figures Track(double tempo) { return Track(*clip_, *model_, tempo); }
  static Figures Track(const anim::Motion& clip, const RecognizerModel& model, double tempo,
                       double velocity_weight = PhaseFollowerSpec{}.velocity_weight) {
    const int lead = anim::LeadingPoseFrames(clip);
    const double lead_time = lead / clip.frame_rate;
    PhaseFollowerSpec spec{.model = model,
                           .action = model.actions[0].name,
                           .floor = std::nullopt,
                           .velocity_weight = velocity_weight};
    auto follower = PhaseFollower::Create(spec, clip.skeleton, clip.frame(lead), "performance");
    EXPECT_TRUE(follower.ok()) << follower.error().message();
    const ActionModel& action = model.actions[0];
    const double first = action.start_time;
    const double last = action.ExampleTime(action.source_frames - 1);
    std::vector<double> errors;
    int in_action = 0;
    for (int i = 0;; ++i) {
      const double t = i / clip.frame_rate;
      const double truth = lead_time + tempo * t;
      if (truth > clip.duration()) break;
      const double time = follower->Push(anim::SampleMotion(clip, truth), t);
      if (truth < first || truth > last) continue;
      ++in_action;
      if (follower->clock().following()) errors.push_back(std::abs(time - truth));
    }
    const testing::ErrorSpread spread = testing::SpreadOf(errors);
    Figures out;
    out.followed = static_cast<double>(errors.size()) / std::max(1, in_action);
    out.median = spread.median;
    out.p90 = spread.p90;
    out.worst = spread.max;
    return out;
  }

  static anim::Motion* clip_;
  static RecognizerModel* model_;
};
anim::Motion* PhaseFollowerTest::clip_ = nullptr;
RecognizerModel* PhaseFollowerTest::model_ = nullptr;

TEST_F(PhaseFollowerTest, TracksTheExampleTimeAtOtherTempos) {
  for (double tempo : {0.7, 1.0, 1.4}) {
    const Figures f = Track(tempo);
    char text[160];
    std::snprintf(text, sizeof text, "median %.3f s, p90 %.3f s, max %.3f s, followed %.0f %%",
                  f.median, f.p90, f.worst, 100 * f.followed);
    RecordProperty("tempo_" + std::to_string(static_cast<int>(tempo * 10)), text);
    std::printf("tempo %.1f: %s\n", tempo, text);
    // measured (this change): 0.7x median 0.029 s, p90 0.079 s; 1.0x 0.000 / 0.000 s; 1.4x
    // 0.061 / 0.091 s (of which 1 / 30 s is the stream's latency: a feature frame is due once
    // a pose at or after it arrives, and the 0.0333333 s file frame time puts each pose just
    // before it); followed 69-77 % of the action part (the recognizer's onset latency and the
    // rest-like ends it does not learn)
    EXPECT_GT(f.followed, 0.6) << tempo;
    EXPECT_LT(f.median, 0.1) << tempo;
    EXPECT_LT(f.p90, 0.15) << tempo;
  }
}

// The same on other takes of the shared set, which did not choose the clock's constants (the
// raise above did), and with the recognizer's own match (velocity_weight 0) for the record
// (docs/recognition.md has the table). Asserted on the takes whose phase is unambiguous; the
// wave repeats its swing, and another cycle of it matches as well as the true one.
TEST_F(PhaseFollowerTest, OtherTakesAndTheRecognizersOwnMatch) {
  const struct {
    const char* name;
    bool repeats;
  } takes[] = {{"bandai2_raise-up-both-hands_normal_001.bvh", false},
               {"bandai1_guide_normal_001.bvh", false},
               {"bandai2_wave-right-hand_normal_001.bvh", true}};
  for (const auto& take : takes) {
    auto read = io::ReadBvh(testing::MocapDir() / take.name);
    ASSERT_TRUE(read.ok()) << read.error().message();
    auto track = ComputeFeatures(read->motion, {}, take.name);
    ASSERT_TRUE(track.ok());
    const auto [first, last] = ActiveRange(*track);
    const std::vector<ActionExample> examples = {{"action", *track, first, last}};
    auto model = TrainRecognizer(examples, {}, {}, {});
    ASSERT_TRUE(model.ok()) << model.error().message();
    for (double weight : {5.0, 0.0}) {
      for (double tempo : {0.7, 1.4}) {
        const Figures f = Track(read->motion, *model, tempo, weight);
        char text[200];
        std::snprintf(text, sizeof text,
                      "%s weight %.0f tempo %.1f: median %.3f s, p90 %.3f s, max %.3f s, "
                      "followed %.0f %%",
                      take.name, weight, tempo, f.median, f.p90, f.worst, 100 * f.followed);
        RecordProperty(std::string(take.name) + "_w" + std::to_string(static_cast<int>(weight)) +
                           "_t" + std::to_string(static_cast<int>(tempo * 10)),
                       text);
        std::printf("%s\n", text);
        if (weight > 0 && !take.repeats) {
          EXPECT_LT(f.median, 0.1) << text;
          EXPECT_LT(f.p90, 0.15) << text;
        }
      }
    }
  }
}

TEST_F(PhaseFollowerTest, UnknownActionIsAnErrorListingTheModels) {
  PhaseFollowerSpec spec{.model = *model_, .action = "jump"};
  auto follower = PhaseFollower::Create(spec, clip_->skeleton, clip_->frame(0), "scene.toml:3:1");
  ASSERT_FALSE(follower.ok());
  EXPECT_EQ(follower.error().where, "scene.toml:3:1");
  EXPECT_NE(follower.error().why.find("no action 'jump'"), std::string::npos);
  EXPECT_NE(follower.error().why.find("raise"), std::string::npos);
}

TEST_F(PhaseFollowerTest, BeforeTheActionTheExampleRunsOnItsOwnClock) {
  PhaseFollowerSpec spec{.model = *model_, .action = "raise", .clock_origin = 0.25};
  auto follower = PhaseFollower::Create(spec, clip_->skeleton, clip_->frame(0), "performance");
  ASSERT_TRUE(follower.ok());
  // standing still in the first pose: never the raise, so the fallback (the example's own rate)
  for (int i = 0; i < 60; ++i) {
    const double t = i / 60.0;
    EXPECT_NEAR(follower->Push(clip_->frame(0), t), t, 1e-9);  // 0 at clock_origin
    EXPECT_FALSE(follower->clock().following());
  }
}

}  // namespace
}  // namespace tandem::recognition
