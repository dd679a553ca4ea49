// CIPC synthesis cost per frame for both characters of the take-10 salsa pair (issue 6 budget:
// <= 1 ms per frame): interaction planning (the reference replay and the edited plan with Eq. 7,
// D = 0.2 m, W = 0.3 rad/s) plus motion planning (pendulum frames, footstep pattern, leg IK) of
// both characters; and the parts on their own. One benchmark iteration is one capture frame.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>

#include "mocap_data.h"
#include "tandem/cipc/motion_map.h"
#include "tandem/cipc/synth.h"
#include "tandem/io/bvh.h"

namespace {

using namespace tandem;
using namespace tandem::cipc;

template <typename T>
T OrDie(Result<T> r) {
  if (!r) {
    std::fprintf(stderr, "%s\n", r.error().message().c_str());
    std::abort();
  }
  return std::move(*r);
}

struct Fixture {
  CipcReference reference;
  std::array<std::optional<CapturedCharacter>, 2> characters;
  Fixture() {
    std::array<anim::Motion, 2> takes;
    const char* names[2] = {"cmu_60_10_salsa_take10_personA_scaled.bvh",
                            "cmu_61_10_salsa_take10_personB_scaled.bvh"};
    for (int c = 0; c < 2; ++c)
      takes[c] = OrDie(io::ReadBvh(testing::MocapDir() / names[c])).motion;
    const PairCapture capture = OrDie(ExtractPairCapture(takes[0], "A", takes[1], "B"));
    const CipcModel model = OrDie(MakeCipcModel(DefaultCipcSpec(capture)));
    const CipcFit fit = OrDie(FitCipc(capture, model));
    reference = MakeCipcReference(capture, fit);
    for (int c = 0; c < 2; ++c) characters[c] = OrDie(PrepareCharacter(takes[c], names[c]));
  }
};

const Fixture& Data() {
  static const Fixture fixture;
  return fixture;
}

const PlannerOptions kEdit{.distance_offset = 0.2, .turn_offset = 0.3};

// Everything `tandem cipc synth` does per frame, both characters, except writing files.
struct Synthesis {
  InteractionPlanner replay;
  InteractionPlanner plan;
  std::array<MotionMapper, 2> mappers;
  int frame = 0;
  explicit Synthesis(const Fixture& d, MappingMode mode)
      : replay(OrDie(InteractionPlanner::Create(d.reference, {.online_optimization = false}))),
        plan(OrDie(InteractionPlanner::Create(d.reference, kEdit))),
        mappers{MotionMapper(*d.characters[0], mode), MotionMapper(*d.characters[1], mode)} {}
  void Step() {
    if (frame > 0) {
      replay.Step();
      plan.Step();
    }
    const auto ref = MakePendulumFrames(replay.reference().model, replay.current().state);
    const auto now = MakePendulumFrames(plan.reference().model, plan.current().state);
    for (int c = 0; c < 2; ++c) benchmark::DoNotOptimize(mappers[c].Map(frame, ref[c], now[c]));
    ++frame;
  }
};

void RunSynthesis(benchmark::State& state, MappingMode mode) {
  const Fixture& d = Data();
  auto synth = std::make_unique<Synthesis>(d, mode);
  for (auto _ : state) {
    if (synth->frame == d.reference.num_frames()) {
      state.PauseTiming();
      synth = std::make_unique<Synthesis>(d, mode);
      state.ResumeTiming();
    }
    synth->Step();
  }
  state.SetItemsProcessed(state.iterations());  // frames: the time per iteration is per frame
}

void BM_SynthesisPerFrameBothCharacters(benchmark::State& state) {
  RunSynthesis(state, MappingMode::kFootsteps);
}
BENCHMARK(BM_SynthesisPerFrameBothCharacters)->Unit(benchmark::kMicrosecond);

void BM_StitchBaselinePerFrameBothCharacters(benchmark::State& state) {
  RunSynthesis(state, MappingMode::kStitch);
}
BENCHMARK(BM_StitchBaselinePerFrameBothCharacters)->Unit(benchmark::kMicrosecond);

// Interaction planning alone: one edited CIPC step with Eq. 7 (two 0.4 s predictions).
void BM_PlannerStepWithOnlineOptimization(benchmark::State& state) {
  const Fixture& d = Data();
  auto plan =
      std::make_unique<InteractionPlanner>(OrDie(InteractionPlanner::Create(d.reference, kEdit)));
  for (auto _ : state) {
    if (plan->current().frame + 1 == d.reference.num_frames()) {
      state.PauseTiming();
      plan = std::make_unique<InteractionPlanner>(
          OrDie(InteractionPlanner::Create(d.reference, kEdit)));
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(plan->Step());
  }
}
BENCHMARK(BM_PlannerStepWithOnlineOptimization)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
