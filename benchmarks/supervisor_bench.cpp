// The supervisor's cost (issue 16's budgets): per control tick with 10 controllers in the pool
// (<= 5 us per character), and one supervised character's whole step against the plain KD
// pipeline's (<= 1.3x). The character is the project's own walk (examples/walk_wave.bvh).
//   Supervisor/tick/10_controllers  the supervisor's work in a step, arbitrating every step: the
//       active clip has ended, so the nine others are asked for their bids (Eq. 1 searches) and
//       decline (threshold 0); no physics step.
//   Supervisor/step/plain_kd        Simulation::Step of the walker under the KD controller.
//   Supervisor/step/supervised      the same walker under a supervisor, its tracking controller
//       active (dynamic, following the same walk), arbitrating at 60 Hz.
#include <benchmark/benchmark.h>

#include <memory>
#include <optional>

#include "mocap_data.h"
#include "tandem/control/simulation.h"
#include "tandem/controllers/registry.h"
#include "tandem/io/bvh.h"
#include "tandem/supervisor/supervisor.h"

namespace {

using namespace tandem;

const anim::Motion& Walk() {
  static const anim::Motion walk = [] {
    auto bvh = io::ReadBvh(testing::SourceDir() / "examples" / "walk_wave.bvh");
    if (!bvh) std::abort();
    return bvh->motion;
  }();
  return walk;
}

control::Simulation MakeSim() {
  auto setup = control::PrepareCharacter("walker", Walk());
  if (!setup) std::abort();
  setup->kd.support.alpha = 0.5;
  setup->loop = true;
  control::SimulationSpec spec;
  spec.characters.push_back(std::move(*setup));
  auto sim = control::Simulation::Create(std::move(spec));
  if (!sim) std::abort();
  return std::move(*sim);
}

// A pool of `clips` clip definitions (each a clip controller and its tracking one): the first
// unlooped (it ends), the others looped with threshold `others_threshold`.
supervisor::Supervisor& Supervise(control::Simulation& sim, int clips, double others_threshold,
                                  double rate) {
  const controllers::ControllerRegistry registry = controllers::DefaultControllerRegistry();
  std::vector<controllers::PoolEntry> pool;
  for (int i = 0; i < clips; ++i) {
    controllers::ControllerConfig config{.name = "clip" + std::to_string(i),
                                         .clips = {sim.spec().characters[0].motion},
                                         .loop = i > 0,
                                         .threshold = i > 0 ? others_threshold : 0.2,
                                         .kd = *sim.kd_params(0),
                                         .settle_time = 1e9};  // the tracking one keeps it
    auto entries = registry.Create(config, sim.spec().characters[0].body);
    if (!entries) std::abort();
    const int offset = static_cast<int>(pool.size());
    for (auto& e : *entries) {
      if (e.follow_through >= 0) e.follow_through += offset;
      pool.push_back(std::move(e));
    }
  }
  auto sup = supervisor::Supervisor::Create({.character = 0, .rate = rate}, std::move(pool), sim);
  if (!sup) std::abort();
  return static_cast<supervisor::Supervisor&>(sim.AddHook(std::move(*sup)));
}

void BM_Tick(benchmark::State& state) {
  control::Simulation sim = MakeSim();
  supervisor::Supervisor& sup = Supervise(sim, 5, 0.0, 1000.0);
  // past the unlooped clip's end: its status is "succeeded" at every tick
  while (sim.time() < Walk().duration() + 0.1) sim.Step();
  if (sup.active_index() != 0) {
    state.SkipWithError("the ended clip was taken over");
    return;
  }
  for (auto _ : state) {
    sup.BeforeStep(sim);
    sup.AfterStep(sim);
  }
  state.counters["controllers"] = sup.pool_size();
  state.counters["dynamic"] = sim.dynamic(0);
}

void BM_StepPlain(benchmark::State& state) {
  control::Simulation sim = MakeSim();
  for (auto _ : state) {
    if (sim.time() > 3.5) {
      state.PauseTiming();
      sim = MakeSim();
      state.ResumeTiming();
    }
    sim.Step();
  }
  // Google Benchmark's CSV reporter needs the same counters in every run
  state.counters["controllers"] = 0;
  state.counters["dynamic"] = sim.dynamic(0);
}

void BM_StepSupervised(benchmark::State& state) {
  std::optional<control::Simulation> sim;
  supervisor::Supervisor* sup = nullptr;
  const auto restart = [&] {
    sim.emplace(MakeSim());
    sup = &Supervise(*sim, 1, 0.2, 60.0);
    sup->Request(1, "benchmark");  // the walk's tracking controller: dynamic from the first step
    sim->Step();
  };
  restart();
  for (auto _ : state) {
    if (sim->time() > 3.5) {
      state.PauseTiming();
      restart();
      state.ResumeTiming();
    }
    sim->Step();
  }
  state.counters["controllers"] = sup->pool_size();
  state.counters["dynamic"] = sim->dynamic(0);
}

}  // namespace

BENCHMARK(BM_Tick)->Name("Supervisor/tick/10_controllers")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepPlain)->Name("Supervisor/step/plain_kd")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepSupervised)->Name("Supervisor/step/supervised")->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
