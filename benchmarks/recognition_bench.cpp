// Recognition cost per performance frame with the actions of examples/recognition (each trained
// on its normal take from the shared captures): the first ten (the budget's count) and all
// eleven, the PCA recognizer against the DTW baseline, and the feature extraction that feeds
// both (per frame of a 30 Hz track). Budget (architecture.md): recognition <= 20 us per frame
// for 10 actions.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <vector>

#include "mocap_data.h"
#include "tandem/anim/body_model.h"
#include "tandem/anim/ik.h"
#include "tandem/anim/kinematics.h"
#include "tandem/anim/retarget.h"
#include "tandem/anim/sampling.h"
#include "tandem/control/ls_compositor.h"
#include "tandem/control/ls_policy.h"
#include "tandem/io/bvh.h"
#include "tandem/recognition/dtw.h"
#include "tandem/recognition/example_clock.h"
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
    {"kick", "bandai1_kick_normal_001.bvh"},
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

// The fixture's model with its first `count` actions (each action's model is independent of the
// others).
RecognizerModel FirstActions(const RecognizerModel& model, std::int64_t count) {
  RecognizerModel out = model;
  out.actions.resize(static_cast<std::size_t>(count));
  return out;
}

void BM_PcaRecognizerStep(benchmark::State& state) {
  const Fixture& d = Data();
  const RecognizerModel model = FirstActions(d.model, state.range(0));
  auto recognizer = Recognizer::Create(model);
  int f = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(recognizer->Step(d.performance.frame(f), d.performance.free[f]));
    f = (f + 1) % d.performance.num_frames;
  }
  state.counters["actions"] = static_cast<double>(model.actions.size());
}
BENCHMARK(BM_PcaRecognizerStep)->Arg(10)->Arg(11);

void BM_DtwBaselineStep(benchmark::State& state) {
  const Fixture& d = Data();
  const RecognizerModel model = FirstActions(d.model, state.range(0));
  auto recognizer = DtwRecognizer::Create(model);
  int f = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(recognizer->Step(d.performance.frame(f), d.performance.free[f]));
    f = (f + 1) % d.performance.num_frames;
  }
  state.counters["actions"] = static_cast<double>(model.actions.size());
}
BENCHMARK(BM_DtwBaselineStep)->Arg(10)->Arg(11);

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

// The LS half of the pipeline on one capture frame: x from constraint states, the slerp blend,
// and pose repair to a grip 12 cm away plus a planted foot (budget: repair <= 200 us).
void BM_LsComposeAndRepair(benchmark::State& state) {
  const anim::Motion motion = LoadMotion("bandai2_wave-right-hand_normal_001.bvh");
  const anim::Skeleton& sk = motion.skeleton;
  const auto body = anim::BuildBodyModel(sk, anim::ForwardKinematics(sk, motion.frame(0)));
  const std::vector<int> effectors = {
      body->body(anim::Segment::kHead).joint, body->body(anim::Segment::kHandLeft).joint,
      body->body(anim::Segment::kHandRight).joint, body->body(anim::Segment::kFootLeft).joint,
      body->body(anim::Segment::kFootRight).joint};
  const std::vector<std::uint8_t> performer = {0, 0, 0, 1, 1};
  const std::vector<std::uint8_t> character = {0, 0, 1, 0, 0};
  const anim::Pose q_rt = motion.frame(60);
  const anim::Pose q_exp = motion.frame(120);
  const auto world = anim::ForwardKinematics(sk, q_rt);
  const anim::IkTarget targets[] = {
      {effectors[2], world[effectors[2]].translation + Vec3(0.08, 0.05, 0.07)},
      {effectors[3], world[effectors[3]].translation}};
  for (auto _ : state) {
    const std::vector<double> x = control::LsWeights(sk, effectors, performer, character);
    const anim::Pose q_hat = control::ComposeLsPose(q_rt, q_exp, x);
    benchmark::DoNotOptimize(anim::SolveIk(sk, q_hat, targets));
  }
}
BENCHMARK(BM_LsComposeAndRepair)->Unit(benchmark::kMicrosecond);

// The whole LS policy per performer frame, as `tandem serve` runs it (control/ls_policy.h):
// contact states, x, the blend and repair of the gripping hand onto a bar, with hinge elbows and
// joint ranges. Performer: the Bandai wave; example: the CMU 01_14 dangle retargeted onto it.
void BM_LsPolicyApply(benchmark::State& state) {
  const anim::Motion performer = LoadMotion("bandai2_wave-right-hand_normal_001.bvh");
  const anim::Motion capture = LoadMotion("cmu_01_14_playground_climb_jumpdown_dangle_iclone.bvh");
  const anim::Skeleton& sk = performer.skeleton;
  const auto body = anim::BuildBodyModel(sk, anim::ForwardKinematics(sk, performer.frame(0)));
  const auto source_body = anim::BuildBodyModel(
      capture.skeleton, anim::ForwardKinematics(capture.skeleton, capture.frame(0)));
  if (!body || !source_body) {
    state.SkipWithError("cannot build the body models");
    return;
  }
  control::LsPolicySpec spec;
  spec.body = *body;
  spec.skeleton = sk;
  spec.reference = performer.frame(0);
  spec.example = anim::RetargetMotion(anim::ExtractRange(capture, 5.9, 7.1), *source_body, sk,
                                      *body, spec.reference);
  spec.constraints.push_back({.effector = anim::Segment::kHandLeft,
                              .start = 0,
                              .end = spec.example.duration(),
                              .target_w = Vec3(0.2, 0.1, 2.3)});
  // /1: the simulated character touches the floor with both feet where the performer stands
  // (the touch path: a second LsWeights, per-joint halflives, the performer's root)
  const std::vector<std::uint8_t> feet = {0, 0, 0, 1, 1};
  std::span<const std::uint8_t> touching;
  if (state.range(0) == 1) {
    spec.performer_constrained = feet;
    touching = feet;
  }
  auto policy = control::LsPolicy::Create(spec);
  if (!policy) {
    state.SkipWithError(policy.error().message().c_str());
    return;
  }
  int f = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(policy->Apply(performer.frame(f), f / performer.frame_rate,
                                           1 / performer.frame_rate, touching));
    f = (f + 1) % performer.num_frames;
  }
  state.counters["iterations_last"] = policy->last().iterations;
}
BENCHMARK(BM_LsPolicyApply)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// What follows a performer for q_exp's time (recognition/example_clock.h), per 30 Hz performer
// pose as `tandem serve` runs it: features of the pose, the recognizer with the fixture's
// actions (10 or 11), the phase match and the clock. Performer: the happy byebye, following the
// byebye action; after each pass over the clip the follower starts over.
void BM_PhaseFollowerPush(benchmark::State& state) {
  const Fixture& d = Data();
  const anim::Motion performer = LoadMotion("bandai1_byebye_happy_001.bvh");
  recognition::PhaseFollowerSpec spec{
      .model = FirstActions(d.model, state.range(0)), .action = "byebye", .floor = std::nullopt};
  auto follower =
      recognition::PhaseFollower::Create(spec, performer.skeleton, performer.frame(0), "bench");
  if (!follower) {
    state.SkipWithError(follower.error().message().c_str());
    return;
  }
  const anim::Motion poses = anim::ResampleMotion(performer, 30.0);
  std::vector<anim::Pose> frames;
  for (int f = 0; f < poses.num_frames; ++f) frames.push_back(poses.frame(f));
  std::size_t f = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(follower->Push(frames[f], static_cast<double>(f) / 30.0));
    if (++f == frames.size()) {
      f = 0;
      follower->Reset();
    }
  }
  state.counters["actions"] = static_cast<double>(spec.model.actions.size());
}
BENCHMARK(BM_PhaseFollowerPush)->Arg(10)->Arg(11)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
