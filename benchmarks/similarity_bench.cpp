// The nearest frame of a 10 000-frame clip library by Eq. 1's weighted L1 similarity
// (anim/pose_index.h): PoseIndex's branch and bound against the linear scan, per query. The
// library is synthetic but shaped like motion capture: 20 clips of 500 frames at 30 Hz, 19 joints
// each with a rotation vector (a sum of three sines of 0.2-2.5 Hz about the clip's own pose, within
// [-1.5, 1.5] rad) and its angular velocity, so dims = 6 x 19 = 114; joint weights fall from the
// trunk to the hands and feet (the paper's example), velocity weights are a tenth of them.
// Queries: "near" a library frame with noise (a character's state close to a keyframe, the case
// the kinematic controllers bid on), "far" a random pose and velocity unlike every frame, "mixed"
// nine near for one far. Each by block size. Budget: Nearest <= 50 us per query.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <map>
#include <numbers>
#include <random>
#include <vector>

#include "tandem/anim/pose_index.h"

namespace {

using tandem::anim::PoseIndex;

constexpr int kJoints = 19;
constexpr int kDims = 6 * kJoints;  // rotation vectors of all joints, then angular velocities
constexpr int kClips = 20;
constexpr int kFramesPerClip = 500;
constexpr double kFrameRate = 30;
constexpr int kQueries = 512;

// hips, spine, chest, neck, head; each arm: clavicle, upper arm, forearm, hand; each leg: thigh,
// shin, foot
constexpr std::array<double, kJoints> kJointWeights = {
    1.0, 1.0, 0.9, 0.5, 0.3, 0.4, 0.6, 0.4, 0.2, 0.4, 0.6, 0.4, 0.2, 0.8, 0.6, 0.3, 0.8, 0.6, 0.3};

enum QueryKind { kNear, kFar, kMixed };

struct Data {
  std::vector<double> features;                 // (kClips * kFramesPerClip x kDims)
  std::vector<double> weights;                  // (kDims)
  std::vector<std::vector<double>> queries[3];  // by QueryKind, kQueries each
};

Data MakeData() {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> offset(-0.6, 0.6), amplitude(0.05, 0.3),
      frequency(0.2, 2.5), phase(0, 2 * std::numbers::pi), uniform(-1.5, 1.5);
  std::normal_distribution<double> unit(0, 1);
  constexpr int kPositions = kDims / 2;
  Data data;
  for (int c = 0; c < kClips; ++c) {
    std::array<double, kPositions> base;
    std::array<std::array<std::array<double, 3>, 3>, kPositions> sines;  // a, omega, phi
    for (int d = 0; d < kPositions; ++d) {
      base[d] = offset(rng);
      for (auto& s : sines[d]) {
        s = {amplitude(rng), 2 * std::numbers::pi * frequency(rng), phase(rng)};
      }
    }
    for (int f = 0; f < kFramesPerClip; ++f) {
      const double t = f / kFrameRate;
      std::array<double, kDims> row{};
      for (int d = 0; d < kPositions; ++d) {
        row[d] = base[d];
        for (const auto& [a, omega, phi] : sines[d]) {
          row[d] += a * std::sin(omega * t + phi);
          row[kPositions + d] += a * omega * std::cos(omega * t + phi);
        }
      }
      data.features.insert(data.features.end(), row.begin(), row.end());
    }
  }
  data.weights.resize(kDims);
  for (int d = 0; d < kPositions; ++d) {
    data.weights[d] = kJointWeights[d / 3];
    data.weights[kPositions + d] = 0.1 * kJointWeights[d / 3];
  }

  const int num_frames = kClips * kFramesPerClip;
  std::uniform_int_distribution<int> frame(0, num_frames - 1);
  auto near = [&] {
    const double* row = data.features.data() + static_cast<std::size_t>(frame(rng)) * kDims;
    std::vector<double> q(row, row + kDims);
    for (int d = 0; d < kDims; ++d) q[d] += (d < kPositions ? 0.05 : 0.5) * unit(rng);
    return q;
  };
  auto far = [&] {
    std::vector<double> q(kDims);
    for (int d = 0; d < kDims; ++d) q[d] = d < kPositions ? uniform(rng) : 2 * unit(rng);
    return q;
  };
  for (int i = 0; i < kQueries; ++i) {
    data.queries[kNear].push_back(near());
    data.queries[kFar].push_back(far());
    data.queries[kMixed].push_back(i % 10 == 9 ? far() : near());
  }
  return data;
}

const Data& SharedData() {
  static const Data data = MakeData();
  return data;
}

// One index per block size, checked once against the scan (every fourth query of each kind).
const PoseIndex* IndexFor(int block_size, benchmark::State& state) {
  static std::map<int, PoseIndex> indexes;
  if (auto it = indexes.find(block_size); it != indexes.end()) return &it->second;
  const Data& data = SharedData();
  auto index = PoseIndex::Build(data.features, kDims, data.weights, block_size);
  if (!index.ok()) {
    state.SkipWithError(index.error().message().c_str());
    return nullptr;
  }
  for (const auto& queries : data.queries) {
    for (std::size_t i = 0; i < queries.size(); i += 4) {
      const PoseIndex::Match fast = index->Nearest(queries[i]);
      const PoseIndex::Match slow = index->NearestBruteForce(queries[i]);
      if (fast.frame != slow.frame || fast.similarity != slow.similarity) {
        state.SkipWithError("Nearest differs from the linear scan");
        return nullptr;
      }
    }
  }
  return &indexes.emplace(block_size, std::move(*index)).first->second;
}

// One query per iteration, cycling through the kind's queries. Arg: the block size.
void BM_PoseIndexNearest(benchmark::State& state, QueryKind kind) {
  const PoseIndex* index = IndexFor(static_cast<int>(state.range(0)), state);
  if (index == nullptr) return;
  const auto& queries = SharedData().queries[kind];
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(index->Nearest(queries[i]));
    i = (i + 1) % queries.size();
  }
  state.SetItemsProcessed(state.iterations());
}
// Block sizes around the default (32), and one block of the whole library (early abandoning
// alone, no pruning).
void BlockSizes(benchmark::internal::Benchmark* b) {
  for (const int size : {8, 16, 32, 64, 128, kClips * kFramesPerClip}) b->Arg(size);
  b->Unit(benchmark::kMicrosecond);
}
BENCHMARK_CAPTURE(BM_PoseIndexNearest, near, kNear)->Apply(BlockSizes);
BENCHMARK_CAPTURE(BM_PoseIndexNearest, far, kFar)->Apply(BlockSizes);
BENCHMARK_CAPTURE(BM_PoseIndexNearest, mixed, kMixed)->Apply(BlockSizes);

// The scan costs the same for every query; mixed ones, as above.
void BM_PoseIndexBruteForce(benchmark::State& state) {
  const PoseIndex* index = IndexFor(32, state);
  if (index == nullptr) return;
  const auto& queries = SharedData().queries[kMixed];
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(index->NearestBruteForce(queries[i]));
    i = (i + 1) % queries.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PoseIndexBruteForce)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
