#include "tandem/cipc/fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "mocap_data.h"
#include "tandem/io/bvh.h"

namespace tandem::cipc {
namespace {

PairCapture ReadPair(const std::string& a, const std::string& b) {
  auto clip_a = io::ReadBvh(testing::MocapDir() / a);
  auto clip_b = io::ReadBvh(testing::MocapDir() / b);
  EXPECT_TRUE(clip_a.ok() && clip_b.ok());
  auto pair = ExtractPairCapture(clip_a->motion, a, clip_b->motion, b);
  EXPECT_TRUE(pair.ok()) << pair.error().message();
  return *pair;
}

// The first `frames` frames of a capture.
PairCapture Head(PairCapture pair, int frames) {
  pair.num_frames = frames;
  for (int c = 0; c < 2; ++c) {
    pair.com[c].resize(frames);
    pair.com_height[c].resize(frames);
  }
  return pair;
}

constexpr const char* kTake10A = "cmu_60_10_salsa_take10_personA_scaled.bvh";
constexpr const char* kTake10B = "cmu_61_10_salsa_take10_personB_scaled.bvh";

struct PairFiles {
  const char* a;
  const char* b;
};

class FitOnSalsa : public ::testing::TestWithParam<PairFiles> {};

// The acceptance figure of issue 6: ground-projected COM RMS <= 3 cm per character.
TEST_P(FitOnSalsa, ComRmsWithinThreeCentimetres) {
  const PairCapture pair = ReadPair(GetParam().a, GetParam().b);
  auto model = MakeCipcModel(DefaultCipcSpec(pair));
  ASSERT_TRUE(model.ok()) << model.error().message();
  int last_stage = 0;
  auto fit = FitCipc(pair, *model, {}, [&](int done, int total) {
    EXPECT_EQ(done, last_stage + 1);
    EXPECT_LE(done, total);
    last_stage = done;
  });
  ASSERT_TRUE(fit.ok()) << fit.error().message();
  std::printf(
      "%s + %s: COM RMS %.2f / %.2f cm (max %.2f / %.2f), %.2f s (CPU %.2f s) for %.2f s of "
      "capture (%.1fx real time, this build), %ld frames simulated\n",
      GetParam().a, GetParam().b, 100 * fit->com_rms_m[0], 100 * fit->com_rms_m[1],
      100 * fit->com_max_m[0], 100 * fit->com_max_m[1], fit->fit_seconds, fit->fit_cpu_seconds,
      pair.duration(), fit->realtime_factor, fit->simulated_frames);
  EXPECT_EQ(last_stage, fit->stages);
  EXPECT_EQ(static_cast<int>(fit->keyframes.size()), fit->stages);
  EXPECT_GE(fit->keyframes.back().time, pair.duration());
  for (int c = 0; c < 2; ++c) {
    EXPECT_LE(fit->com_rms_m[c], 0.03) << "character " << c + 1;
    // the capture-derived keyframes alone drift off (the paper's Fig. 4a)
    EXPECT_LT(fit->com_rms_m[c], 0.5 * fit->initial_com_rms_m[c]) << "character " << c + 1;
  }
  EXPECT_EQ(static_cast<int>(fit->states.size()), pair.num_frames);
  EXPECT_EQ(static_cast<int>(fit->pendulum_com[0].size()), pair.num_frames);
}

INSTANTIATE_TEST_SUITE_P(BothPairs, FitOnSalsa,
                         ::testing::Values(PairFiles{kTake10A, kTake10B},
                                           PairFiles{"cmu_60_05_salsa_take05_personA_scaled.bvh",
                                                     "cmu_61_05_salsa_take05_personB_scaled.bvh"}));

TEST(Fit, IsDeterministic) {
  const PairCapture pair = Head(ReadPair(kTake10A, kTake10B), 241);  // 2 s
  auto model = MakeCipcModel(DefaultCipcSpec(pair));
  ASSERT_TRUE(model.ok());
  auto first = FitCipc(pair, *model);
  auto second = FitCipc(pair, *model);
  ASSERT_TRUE(first.ok() && second.ok());
  ASSERT_EQ(first->keyframes.size(), second->keyframes.size());
  for (std::size_t j = 0; j < first->keyframes.size(); ++j) {
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(std::memcmp(&first->keyframes[j].params[c], &second->keyframes[j].params[c],
                            sizeof(InteractionParams)),
                0);
    }
  }
  EXPECT_EQ(first->com_rms_m, second->com_rms_m);
}

TEST(Fit, WithoutOptimizationKeepsCaptureDerivedKeyframes) {
  const PairCapture pair = Head(ReadPair(kTake10A, kTake10B), 121);  // 1 s
  auto model = MakeCipcModel(DefaultCipcSpec(pair));
  ASSERT_TRUE(model.ok());
  auto fit = FitCipc(pair, *model, {.optimize = false});
  ASSERT_TRUE(fit.ok()) << fit.error().message();
  EXPECT_EQ(fit->stages, 0);
  EXPECT_EQ(fit->com_rms_m, fit->initial_com_rms_m);
  EXPECT_EQ(fit->keyframes.size(), 6u);  // 0, 0.2, ..., 1.0 s
  // the starting keyframes are the capture's distance
  const double d0 = (pair.com[0][0] - pair.com[1][0]).norm();
  EXPECT_NEAR(fit->keyframes[0].params[0].desired_distance, d0, 0.05);
}

TEST(Fit, RefusesBadOptions) {
  const PairCapture pair = Head(ReadPair(kTake10A, kTake10B), 30);
  auto model = MakeCipcModel(DefaultCipcSpec(pair));
  ASSERT_TRUE(model.ok());
  auto fit = FitCipc(pair, *model, {.stage_keyframes = 4, .window_keyframes = 3});
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().where, "window_keyframes");
  auto zero = FitCipc(pair, *model, {.keyframe_interval = 0});
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().where, "keyframe_interval");
}

TEST(SampleKeyframes, LinearBetweenAndHeldOutside) {
  std::vector<CipcKeyframe> keys(2);
  keys[0].time = 0.0;
  keys[1].time = 0.2;
  keys[0].params[0].desired_distance = 1.0;
  keys[1].params[0].desired_distance = 2.0;
  keys[1].params[1].feedforward_lateral = 0.4;
  EXPECT_NEAR(SampleKeyframes(keys, 0.05)[0].desired_distance, 1.25, 1e-12);
  EXPECT_NEAR(SampleKeyframes(keys, 0.15)[1].feedforward_lateral, 0.3, 1e-12);
  EXPECT_EQ(SampleKeyframes(keys, -1.0)[0].desired_distance, 1.0);
  EXPECT_EQ(SampleKeyframes(keys, 5.0)[0].desired_distance, 2.0);
}

}  // namespace
}  // namespace tandem::cipc
