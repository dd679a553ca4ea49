#include "tandem/recognition/recognizer.h"

#include <gtest/gtest.h>

#include <map>

#include "mocap_data.h"
#include "tandem/io/bvh.h"
#include "tandem/recognition/dtw.h"

namespace tandem::recognition {
namespace {

FeatureTrack Track(const std::string& name) {
  auto clip = io::ReadBvh(testing::MocapDir() / name);
  EXPECT_TRUE(clip.ok()) << clip.error().message();
  auto track = ComputeFeatures(clip->motion, {}, name);
  EXPECT_TRUE(track.ok()) << track.error().message();
  return *track;
}

// A track that stands still in the clip's first pose for `frames` frames.
FeatureTrack StandStill(const FeatureTrack& track, int frames) {
  FeatureTrack out = SliceTrack(track, 0, 0);
  out.num_frames = frames;
  out.values.clear();
  for (int f = 0; f < frames; ++f) {
    for (int i = 0; i < kFeatureSize; ++i) {
      out.values.push_back(i % kValuesPerEffector >= 3 ? 0.0 : track.frame(0)[i]);
    }
  }
  out.free.assign(frames, track.free[0]);
  return out;
}

class RecognizerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    wave_ = new FeatureTrack(Track("bandai2_wave-right-hand_normal_001.bvh"));
    raise_ = new FeatureTrack(Track("bandai2_raise-up-both-hands_normal_001.bvh"));
  }
  static void TearDownTestSuite() {
    delete wave_;
    delete raise_;
  }
  static RecognizerModel Train() {
    const std::vector<ActionExample> examples = {{"wave", *wave_}, {"raise", *raise_}};
    auto model = TrainRecognizer(examples, {}, {}, {});
    EXPECT_TRUE(model.ok()) << model.error().message();
    return *model;
  }
  static FeatureTrack* wave_;
  static FeatureTrack* raise_;
};
FeatureTrack* RecognizerTest::wave_ = nullptr;
FeatureTrack* RecognizerTest::raise_ = nullptr;

TEST_F(RecognizerTest, OptionsValidity) {
  EXPECT_TRUE(RecognizerOptions{}.Validate());
  EXPECT_FALSE(RecognizerOptions{.variance_share = 0}.Validate());
  EXPECT_FALSE(RecognizerOptions{.variance_share = 1.5}.Validate());
  EXPECT_FALSE(RecognizerOptions{.alpha = 0}.Validate());
  EXPECT_FALSE(RecognizerOptions{.tolerance = -1}.Validate());
  EXPECT_FALSE(RecognizerOptions{.distinct_share = 1}.Validate());
  EXPECT_FALSE(RecognizerOptions{.negative_share = 0}.Validate());
  EXPECT_FALSE(RecognizerOptions{.negative_share = 1.01}.Validate());
}

TEST_F(RecognizerTest, DropsTheRestPoseFromTheExample) {
  const RecognizerModel model = Train();
  ASSERT_EQ(model.actions.size(), 2u);
  for (const ActionModel& a : model.actions) {
    EXPECT_LT(a.num_frames, a.source_frames) << a.name;
    EXPECT_GT(a.num_frames, a.source_frames / 3) << a.name;
    EXPECT_EQ(a.frames.size(), static_cast<std::size_t>(a.num_frames));
  }
}

TEST_F(RecognizerTest, RecognizesTheExamplesThemselvesAndTracksThePhase) {
  auto recognizer = Recognizer::Create(Train());
  ASSERT_TRUE(recognizer.ok()) << recognizer.error().message();
  const auto out = RecognizeTrack(*recognizer, *wave_);
  int as_wave = 0;
  int as_other = 0;
  for (const Recognition& r : out) {
    as_wave += r.action == 0;
    as_other += r.action == 1;
  }
  EXPECT_GT(as_wave, 0.7 * wave_->num_frames);
  EXPECT_LT(as_other, 0.05 * wave_->num_frames);
  // played back in order, the matched phase mostly goes forward with the frame
  const auto raise_out = RecognizeTrack(*recognizer, *raise_);
  int last = -1;
  int forward = 0;
  int counted = 0;
  for (const Recognition& r : raise_out) {
    if (r.action != 1) continue;
    EXPECT_GE(r.confidence, 0.0);
    EXPECT_LE(r.confidence, 1.0);
    EXPECT_GE(r.phase, 0.0);
    EXPECT_LE(r.phase, 1.0);
    if (last >= 0) {
      forward += r.example_frame >= last;
      ++counted;
    }
    last = r.example_frame;
  }
  ASSERT_GT(counted, 10);
  EXPECT_GT(forward, 0.8 * counted);
}

TEST_F(RecognizerTest, StandingStillIsNotAnAction) {
  auto recognizer = Recognizer::Create(Train());
  ASSERT_TRUE(recognizer.ok());
  for (const FeatureTrack* track : {wave_, raise_}) {
    for (const Recognition& r : RecognizeTrack(*recognizer, StandStill(*track, 60))) {
      EXPECT_EQ(r.action, -1);
    }
  }
}

int Onsets(const std::vector<Recognition>& out) {
  int onsets = 0;
  int previous = -1;
  for (const Recognition& r : out) {
    onsets += r.action >= 0 && r.action != previous;
    previous = r.action;
  }
  return onsets;
}

// Thresholds are calibrated against negatives scored as the recognizer scores them (own free
// sets and their supersets, smoothing, hold), so a trained negative is not recognized, also when
// the contact detector sees more effectors free, and a model without it still fires there.
TEST_F(RecognizerTest, NegativesAreNotRecognized) {
  const FeatureTrack gestures = Track("cmu_131_01_start_walk_stop_maxrelease.bvh");
  const std::vector<ActionExample> examples = {{"wave", *wave_}, {"raise", *raise_}};
  auto plain = Recognizer::Create(*TrainRecognizer(examples, {}, {}, {}));
  ASSERT_TRUE(plain.ok());
  EXPECT_GT(Onsets(RecognizeTrack(*plain, gestures)), 0) << "the negative must matter";

  const std::vector<FeatureTrack> negatives = {gestures};
  auto model = TrainRecognizer(examples, negatives, {}, {});
  ASSERT_TRUE(model.ok()) << model.error().message();
  auto calibrated = Recognizer::Create(*model);
  ASSERT_TRUE(calibrated.ok());
  EXPECT_EQ(Onsets(RecognizeTrack(*calibrated, gestures)), 0);
  FeatureTrack all_free = gestures;
  all_free.free.assign(all_free.num_frames, kAllEffectors);
  EXPECT_EQ(Onsets(RecognizeTrack(*calibrated, all_free)), 0);
  // the examples themselves are still recognized
  EXPECT_GT(Onsets(RecognizeTrack(*calibrated, *wave_)), 0);
  EXPECT_GT(Onsets(RecognizeTrack(*calibrated, *raise_)), 0);
  // and negative_share = 1 is looser than the default
  RecognizerOptions loose;
  loose.negative_share = 1.0;
  auto loose_model = TrainRecognizer(examples, negatives, {}, loose);
  ASSERT_TRUE(loose_model.ok());
  for (std::size_t k = 0; k < examples.size(); ++k) {
    for (int mask = 1; mask < kNumMasks; ++mask) {
      EXPECT_GE(loose_model->actions[k].threshold[mask], model->actions[k].threshold[mask]);
    }
  }
}

TEST_F(RecognizerTest, ComponentsExplainTheChosenShare) {
  const RecognizerModel model = Train();
  auto few = Recognizer::Create(model);
  RecognizerModel more_model = model;
  more_model.options.variance_share = 0.999;
  auto more = Recognizer::Create(more_model);
  ASSERT_TRUE(few.ok() && more.ok());
  const EffectorMask upper =
      MaskOf(Effector::kHead) | MaskOf(Effector::kHandLeft) | MaskOf(Effector::kHandRight);
  EXPECT_GE(few->num_components(0, upper), 1);
  EXPECT_GT(more->num_components(0, upper), few->num_components(0, upper));
  EXPECT_LE(more->num_components(0, upper), 18);
}

TEST_F(RecognizerTest, TrainingErrorsNameTheAction) {
  std::vector<ActionExample> examples = {{"wave", *wave_}, {"wave", *raise_}};
  auto twice = TrainRecognizer(examples, {}, {}, {});
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.error().why.find("two actions are named 'wave'"), std::string::npos);
  examples = {{"", *wave_}};
  EXPECT_FALSE(TrainRecognizer(examples, {}, {}, {}).ok());
  examples = {{"tiny", *wave_, 10, 11}};
  auto tiny = TrainRecognizer(examples, {}, {}, {});
  ASSERT_FALSE(tiny.ok());
  EXPECT_EQ(tiny.error().where, "tiny");
}

TEST_F(RecognizerTest, CreateRejectsInconsistentModels) {
  RecognizerModel model = Train();
  model.actions[1].example.pop_back();
  auto bad = Recognizer::Create(model);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().where.find("actions[1] (raise)"), std::string::npos) << bad.error().where;
  model = Train();
  model.actions[0].threshold[7] = -1;
  EXPECT_FALSE(Recognizer::Create(model).ok());
  model = Train();
  model.actions[0].frames[0] = 100000;
  EXPECT_FALSE(Recognizer::Create(model).ok());
}

TEST_F(RecognizerTest, NoFreeEffectorRecognizesNothing) {
  auto recognizer = Recognizer::Create(Train());
  ASSERT_TRUE(recognizer.ok());
  const Recognition r = recognizer->Step(wave_->frame(wave_->num_frames / 2), 0);
  EXPECT_EQ(r.action, -1);
}

TEST_F(RecognizerTest, DtwBaselineRecognizesTheExampleAndNotStandingStill) {
  auto dtw = DtwRecognizer::Create(Train());
  ASSERT_TRUE(dtw.ok()) << dtw.error().message();
  int as_raise = 0;
  const auto out = RecognizeTrack(*dtw, *raise_);
  for (const Recognition& r : out) as_raise += r.action == 1;
  EXPECT_GT(as_raise, 0.3 * raise_->num_frames);
  for (const Recognition& r : RecognizeTrack(*dtw, StandStill(*wave_, 60))) {
    EXPECT_EQ(r.action, -1);
  }
}

TEST_F(RecognizerTest, DtwRejectsWhatThePcaRecognizerRejects) {
  RecognizerModel model = Train();
  model.actions[0].example.resize(10);
  EXPECT_FALSE(DtwRecognizer::Create(model).ok());
}

}  // namespace
}  // namespace tandem::recognition
