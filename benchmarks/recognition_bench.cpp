// Recognition cost per performance frame with the ten actions of examples/recognition (each
// trained on its normal take from the shared captures): the PCA recognizer against the DTW
// baseline, and the feature extraction that feeds both (per frame of a 30 Hz track). Budget
// (architecture.md): recognition <= 20 us per frame for 10 actions.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>

#include "mocap_data.h"
#include "tandem/io/bvh.h"
#include "tandem/recognition/dtw.h"
#include "tandem/recognition/recognizer.h"

namespace {

using namespace tandem;
using namespace tandem::recognition;

constexpr const char* kActions[][2] = {
    {"wave-right-hand", "bandai2_wave-right-hand_normal_001.bvh"},
    {"wave-left-hand", "bandai2_wave-left-hand_normal_001.bvh"},
    {"wave-both-hands", "bandai2_wave-both-hands_normal_001.bvh"},
    {"raise-up-both-hands", "bandai2_raise-up-both-hands_normal_001.bvh"},
    {"raise-up-left-hand", "bandai2_raise-up-left-hand_normal_001.bvh"},
    {"raise-up-right-hand", "bandai2_raise-up-right-hand_normal_001.bvh"},
    {"byebye", "bandai1_byebye_normal_001.bvh"},
    {"guide", "bandai1_guide_normal_001.bvh"},
    {"punch", "bandai1_punch_normal_001.bvh"},
    {"slash", "bandai1_slash_normal_001.bvh"},
};

anim::Motion LoadMotion(const char* name) {
  auto clip = io::ReadBvh(testing::MocapDir() / name);
  if (!clip) {
    std::fprintf(stderr, "%s\n", clip.error().message().c_str());
    std::abort();
  }
  return clip->motion;
}

FeatureTrack Load(const char* name) {
  auto track = ComputeFeatures(LoadMotion(name), {}, name);
  if (!track) {
    std::fprintf(stderr, "%s\n", track.error().message().c_str());
    std::abort();
  }
  return *track;
}

struct Fixture {
  RecognizerModel model;
  FeatureTrack performance;
  Fixture() {
    std::vector<ActionExample> examples;
    for (const auto& [name, file] : kActions) {
      FeatureTrack track = Load(file);
      const auto [first, last] = ActiveRange(track);
      examples.push_back({name, std::move(track), first, last});
    }
    model = *TrainRecognizer(examples, {}, {}, {});
    performance = Load("bandai1_byebye_happy_001.bvh");
  }
};

const Fixture& Data() {
  static const Fixture fixture;  // built once for all benchmarks of this binary
  return fixture;
}

void BM_PcaRecognizerStep(benchmark::State& state) {
  const Fixture& d = Data();
  auto recognizer = Recognizer::Create(d.model);
  int f = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(recognizer->Step(d.performance.frame(f), d.performance.free[f]));
    f = (f + 1) % d.performance.num_frames;
  }
  state.counters["actions"] = static_cast<double>(d.model.actions.size());
}
BENCHMARK(BM_PcaRecognizerStep);

void BM_DtwBaselineStep(benchmark::State& state) {
  const Fixture& d = Data();
  auto recognizer = DtwRecognizer::Create(d.model);
  int f = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(recognizer->Step(d.performance.frame(f), d.performance.free[f]));
    f = (f + 1) % d.performance.num_frames;
  }
  state.counters["actions"] = static_cast<double>(d.model.actions.size());
}
BENCHMARK(BM_DtwBaselineStep);

void BM_FeaturesPerFrame(benchmark::State& state) {
  const anim::Motion motion = LoadMotion("bandai1_byebye_happy_001.bvh");
  int frames = 0;
  for (auto _ : state) {
    auto track = ComputeFeatures(motion, {}, "byebye");
    frames += track->num_frames;
    benchmark::DoNotOptimize(track);
  }
  // per 30 Hz frame: the whole clip's cost (resampling, body model, FK) over its frames
  state.SetItemsProcessed(frames);
}
BENCHMARK(BM_FeaturesPerFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
