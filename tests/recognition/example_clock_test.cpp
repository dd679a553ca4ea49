// The example clock (recognition/example_clock.h): synthetic recognitions for each branch of its
// rule, then the whole glue (FeatureStream -> Recognizer -> ExampleClock) on a shared Bandai
// take replayed at other tempos.
#include "tandem/recognition/example_clock.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string_view>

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
                       double velocity_weight = PhaseFollowerSpec{}.velocity_weight,
                       double lookalike_share = PhaseFollowerSpec{}.lookalike_share) {
    const double lead_time = anim::LeadingPoseFrames(clip) / clip.frame_rate;
    return Follow(
        clip, model, velocity_weight,
        [&](double t) {
          const double truth = lead_time + tempo * t;
          return truth > clip.duration() ? -1.0 : truth;
        },
        0, lookalike_share);
  }
  // The same for any performance: `performed(t)` is the clip time [s] performed at performance
  // time t, negative past the performance's end. Errors are counted from `from` [s] on.
  template <class Performed>
  static Figures Follow(const anim::Motion& clip, const RecognizerModel& model,
                        double velocity_weight, Performed performed, double from = 0,
                        double lookalike_share = PhaseFollowerSpec{}.lookalike_share) {
    const int lead = anim::LeadingPoseFrames(clip);
    PhaseFollowerSpec spec{.model = model,
                           .action = model.actions[0].name,
                           .floor = std::nullopt,
                           .velocity_weight = velocity_weight,
                           .lookalike_share = lookalike_share};
    auto follower = PhaseFollower::Create(spec, clip.skeleton, clip.frame(lead), "performance");
    EXPECT_TRUE(follower.ok()) << follower.error().message();
    const ActionModel& action = model.actions[0];
    const double first = action.start_time;
    const double last = action.ExampleTime(action.source_frames - 1);
    std::vector<double> errors;
    int in_action = 0;
    for (int i = 0;; ++i) {
      const double t = i / clip.frame_rate;
      const double truth = performed(t);
      if (truth < 0) break;
      const double time = follower->Push(anim::SampleMotion(clip, truth), t);
      if (truth < first || truth > last || t < from) continue;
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
// raise above did), with the recognizer's own match (velocity_weight 0) and with the nearest
// frame anywhere (lookalike_share 1) for the record (docs/recognition.md has the table). The
// wave repeats its swing, and with the nearest frame anywhere another cycle matches as well as
// the true one.
TEST_F(PhaseFollowerTest, OtherTakesAndOtherMatches) {
  const PhaseFollowerSpec defaults;
  const struct {
    const char* label;
    double velocity_weight, lookalike_share;
  } matches[] = {{"default", defaults.velocity_weight, defaults.lookalike_share},
                 {"weight 0", 0.0, defaults.lookalike_share},
                 {"nearest anywhere", defaults.velocity_weight, 1.0}};
  for (const char* name :
       {"bandai2_raise-up-both-hands_normal_001.bvh", "bandai1_guide_normal_001.bvh",
        "bandai2_wave-right-hand_normal_001.bvh"}) {
    auto read = io::ReadBvh(testing::MocapDir() / name);
    ASSERT_TRUE(read.ok()) << read.error().message();
    auto track = ComputeFeatures(read->motion, {}, name);
    ASSERT_TRUE(track.ok());
    const auto [first, last] = ActiveRange(*track);
    const std::vector<ActionExample> examples = {{"action", *track, first, last}};
    auto model = TrainRecognizer(examples, {}, {}, {});
    ASSERT_TRUE(model.ok()) << model.error().message();
    const bool wave = std::string_view(name).find("wave") != std::string_view::npos;
    for (const auto& match : matches) {
      for (double tempo : {0.7, 1.4}) {
        const Figures f =
            Track(read->motion, *model, tempo, match.velocity_weight, match.lookalike_share);
        char text[200];
        std::snprintf(text, sizeof text,
                      "%s %s tempo %.1f: median %.3f s, p90 %.3f s, max %.3f s, followed %.0f %%",
                      name, match.label, tempo, f.median, f.p90, f.worst, 100 * f.followed);
        RecordProperty(std::string(name) + " " + match.label + " " + std::to_string(tempo), text);
        std::printf("%s\n", text);
        if (&match == &matches[0]) {
          EXPECT_LT(f.median, 0.1) << text;
          EXPECT_LT(f.p90, 0.15) << text;
        }
        // measured: p90 2.42 s (0.7x) and 0.92 s (1.4x): the clock on another cycle
        if (&match == &matches[2] && wave) {
          EXPECT_GT(f.p90, 0.5) << text;
        }
      }
    }
  }
}

// A performer who breaks off at 70 % of the action and starts over from 20 %: the clock is
// there again within a second (6 far matches in a row relock it, and the window's median must
// move), on a take whose phase is unambiguous and on the repeating wave.
TEST_F(PhaseFollowerTest, APerformerWhoStartsOverIsFollowedAgain) {
  for (const char* name :
       {"bandai2_raise-up-right-hand_normal_001.bvh", "bandai2_wave-right-hand_normal_001.bvh"}) {
    auto read = io::ReadBvh(testing::MocapDir() / name);
    ASSERT_TRUE(read.ok()) << read.error().message();
    const anim::Motion& clip = read->motion;
    auto track = ComputeFeatures(clip, {}, name);
    ASSERT_TRUE(track.ok());
    const auto [first, last] = ActiveRange(*track);
    const std::vector<ActionExample> examples = {{"action", *track, first, last}};
    auto model = TrainRecognizer(examples, {}, {}, {});
    ASSERT_TRUE(model.ok()) << model.error().message();
    const double begin = track->start_time + first / track->frame_rate;
    const double end = track->start_time + last / track->frame_rate;
    const double lead = anim::LeadingPoseFrames(clip) / clip.frame_rate;
    for (double tempo : {0.7, 1.4}) {
      const double broken_off = (begin + 0.7 * (end - begin) - lead) / tempo;  // [s] performance
      const double again = begin + 0.2 * (end - begin);                        // [s] clip
      const Figures f = Follow(
          clip, *model, PhaseFollowerSpec{}.velocity_weight,
          [&](double t) {
            const double truth =
                t < broken_off ? lead + tempo * t : again + tempo * (t - broken_off);
            return truth > clip.duration() ? -1.0 : truth;
          },
          broken_off + 1.0);
      char text[200];
      std::snprintf(text, sizeof text,
                    "%s tempo %.1f, from 1 s after starting over: median %.3f s, p90 %.3f s, "
                    "max %.3f s, followed %.0f %%",
                    name, tempo, f.median, f.p90, f.worst, 100 * f.followed);
      std::printf("%s\n", text);
      // measured: p90 0.035 / 0.063 s (raise), 0.033 / 0.110 s (wave)
      EXPECT_LT(f.p90, 0.15) << text;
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
