#include "tandem/anim/pose_index.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <string>
#include <thread>
#include <vector>

namespace tandem::anim {
namespace {

constexpr int kDims = 60;  // 30 positions, then their 30 velocities
constexpr double kFrameRate = 30;

// A library of smooth clips like a motion capture one: each position a sum of three sines (0.1 to
// 2 Hz) about an offset of its clip, each velocity the position's derivative.
struct Library {
  std::vector<double> features;  // (num_frames x kDims)
  std::vector<int> clip_starts;  // first frame of each clip, then num_frames
  int num_frames() const { return static_cast<int>(features.size()) / kDims; }
  std::span<const double> frame(int f) const {
    return std::span<const double>(features).subspan(static_cast<std::size_t>(f) * kDims, kDims);
  }
};

Library MakeLibrary(const std::vector<int>& clip_lengths, std::mt19937& rng) {
  std::uniform_real_distribution<double> offset(-0.8, 0.8), amplitude(0.05, 0.25),
      frequency(0.1, 2.0), phase(0, 2 * std::numbers::pi);
  constexpr int kPositions = kDims / 2;
  Library lib;
  for (const int length : clip_lengths) {
    lib.clip_starts.push_back(lib.num_frames());
    struct Sine {
      double a, omega, phi;
    };
    std::vector<double> base(kPositions);
    std::vector<std::vector<Sine>> sines(kPositions);
    for (int d = 0; d < kPositions; ++d) {
      base[d] = offset(rng);
      for (int k = 0; k < 3; ++k) {
        sines[d].push_back({amplitude(rng), 2 * std::numbers::pi * frequency(rng), phase(rng)});
      }
    }
    for (int f = 0; f < length; ++f) {
      const double t = f / kFrameRate;
      std::vector<double> row(kDims);
      for (int d = 0; d < kPositions; ++d) {
        row[d] = base[d];
        for (const Sine& s : sines[d]) {
          row[d] += s.a * std::sin(s.omega * t + s.phi);
          row[kPositions + d] += s.a * s.omega * std::cos(s.omega * t + s.phi);
        }
      }
      lib.features.insert(lib.features.end(), row.begin(), row.end());
    }
  }
  lib.clip_starts.push_back(lib.num_frames());
  return lib;
}

std::vector<double> MakeWeights(std::mt19937& rng) {
  std::uniform_real_distribution<double> position(0.2, 2.0), velocity(0.02, 0.3);
  std::vector<double> w(kDims);
  for (int d = 0; d < kDims; ++d) w[d] = d < kDims / 2 ? position(rng) : velocity(rng);
  return w;
}

// 200 queries: frames of the library (similarity 0), frames with noise, blends of frames of two
// clips, and far ones (out of every box, and uniform noise).
std::vector<std::vector<double>> MakeQueries(const Library& lib, std::mt19937& rng) {
  std::uniform_int_distribution<int> frame(0, lib.num_frames() - 1);
  std::normal_distribution<double> noise(0, 0.03);
  std::uniform_real_distribution<double> uniform(-3, 3);
  std::vector<std::vector<double>> queries;
  for (int i = 0; i < 200; ++i) {
    const auto a = lib.frame(frame(rng));
    std::vector<double> q(a.begin(), a.end());
    if (i < 40) {
      // exactly a frame
    } else if (i < 110) {
      for (double& v : q) v += noise(rng);
    } else if (i < 150) {
      const auto b = lib.frame(frame(rng));
      for (int d = 0; d < kDims; ++d) q[d] = 0.5 * (q[d] + b[d]);
    } else if (i < 175) {
      for (double& v : q) v += 10;
    } else {
      for (double& v : q) v = uniform(rng);
    }
    queries.push_back(std::move(q));
  }
  return queries;
}

// Eq. 1 as the paper writes it, for comparison with Similarity.
double Eq1(std::span<const double> query, std::span<const double> frame,
           const std::vector<double>& w) {
  double s = 0;
  for (std::size_t d = 0; d < w.size(); ++d) s += w[d] * std::fabs(query[d] - frame[d]);
  return s;
}

PoseIndex::Match ScanRange(const PoseIndex& index, std::span<const double> q, int begin, int end) {
  PoseIndex::Match best;
  for (int f = begin; f < end; ++f) {
    const double s = index.Similarity(q, f);
    if (best.frame < 0 || s < best.similarity) best = {f, s};
  }
  return best;
}

struct TestData {
  Library lib;
  std::vector<double> weights;
  std::vector<std::vector<double>> queries;
};

// Made once (the sines are a good part of the tests' time in the ASan debug build); each test
// gets its own copy.
const TestData& SharedData() {
  static const TestData data = [] {
    std::mt19937 rng(20240917);
    TestData d;
    d.lib = MakeLibrary({300, 450, 250, 500, 500}, rng);  // 2000 frames
    d.weights = MakeWeights(rng);
    d.queries = MakeQueries(d.lib, rng);
    return d;
  }();
  return data;
}

class PoseIndexTest : public ::testing::Test {
 protected:
  PoseIndexTest()
      : rng_(7),
        lib_(SharedData().lib),
        weights_(SharedData().weights),
        queries_(SharedData().queries) {}
  std::mt19937 rng_;
  Library lib_;
  std::vector<double> weights_;
  std::vector<std::vector<double>> queries_;
};

TEST_F(PoseIndexTest, NearestEqualsBruteForce) {
  std::vector<PoseIndex::Match> expected;
  {
    auto index = PoseIndex::Build(lib_.features, kDims, weights_);
    ASSERT_TRUE(index.ok()) << index.error().message();
    ASSERT_EQ(index->num_frames(), 2000);
    ASSERT_EQ(index->dims(), kDims);
    for (const auto& q : queries_) expected.push_back(index->NearestBruteForce(q));
  }
  // 32: the default; 16; 1: no pruning inside blocks; 5 and 300: blocks across clip boundaries
  // (300: the blocks are the root level); 4096: one block (only early abandoning). All 200 queries
  // with the default, every fifth with the others (the test stays under a second in the ASan
  // debug build).
  for (const int block_size : {32, 16, 1, 5, 300, 4096}) {
    SCOPED_TRACE("block_size " + std::to_string(block_size));
    auto index = PoseIndex::Build(lib_.features, kDims, weights_, block_size);
    ASSERT_TRUE(index.ok()) << index.error().message();
    for (std::size_t i = 0; i < queries_.size(); i += block_size == 32 ? 1 : 5) {
      const PoseIndex::Match fast = index->Nearest(queries_[i]);
      ASSERT_EQ(fast.frame, expected[i].frame) << "query " << i;
      ASSERT_EQ(fast.similarity, expected[i].similarity) << "query " << i;  // bit for bit
      ASSERT_EQ(fast.similarity, index->Similarity(queries_[i], fast.frame));
      if (i < 40) {
        EXPECT_EQ(fast.similarity, 0.0) << "query " << i << " is a library frame";
      }
    }
  }
}

TEST_F(PoseIndexTest, SimilarityIsEq1) {
  auto index = PoseIndex::Build(lib_.features, kDims, weights_);
  ASSERT_TRUE(index.ok()) << index.error().message();
  for (int i = 0; i < 20; ++i) {
    const int f = 97 * i;
    const double expected = Eq1(queries_[i + 100], lib_.frame(f), weights_);
    EXPECT_NEAR(index->Similarity(queries_[i + 100], f), expected, 1e-12 * expected);
  }
}

TEST_F(PoseIndexTest, RangedSearchEqualsScanOfTheRange) {
  auto index = PoseIndex::Build(lib_.features, kDims, weights_);
  ASSERT_TRUE(index.ok()) << index.error().message();
  std::uniform_int_distribution<int> start(0, 1999), length(1, 600);
  for (std::size_t i = 0; i < queries_.size(); ++i) {
    const auto& q = queries_[i];
    // each clip, then a random range (single frames, block-crossing and clip-crossing ones)
    int begin, end;
    if (i + 1 < lib_.clip_starts.size()) {
      begin = lib_.clip_starts[i];
      end = lib_.clip_starts[i + 1];
    } else {
      begin = start(rng_);
      end = std::min(begin + (i % 7 == 0 ? 1 : length(rng_)), 2000);
    }
    const PoseIndex::Match fast = index->Nearest(q, begin, end);
    const PoseIndex::Match scan = ScanRange(*index, q, begin, end);
    ASSERT_EQ(fast.frame, scan.frame) << "[" << begin << ", " << end << ")";
    ASSERT_EQ(fast.similarity, scan.similarity) << "[" << begin << ", " << end << ")";
  }
  const PoseIndex::Match none = index->Nearest(queries_[0], 700, 700);
  EXPECT_EQ(none.frame, -1);
  EXPECT_EQ(none.similarity, std::numeric_limits<double>::infinity());
}

TEST_F(PoseIndexTest, TiesGoToTheLowestIndex) {
  // frame 1700 (in another clip and block) a copy of frame 40
  std::copy(lib_.frame(40).begin(), lib_.frame(40).end(), lib_.features.begin() + 1700 * kDims);
  auto index = PoseIndex::Build(lib_.features, kDims, weights_);
  ASSERT_TRUE(index.ok()) << index.error().message();
  std::vector<double> q(lib_.frame(1700).begin(), lib_.frame(1700).end());
  EXPECT_EQ(index->Nearest(q).frame, 40);
  q[3] += 0.01;
  EXPECT_EQ(index->Nearest(q).frame, 40);
  EXPECT_EQ(index->NearestBruteForce(q).frame, 40);
  EXPECT_EQ(index->Nearest(q, 41, 2000).frame, 1700);
}

TEST_F(PoseIndexTest, ZeroWeightsIgnoreADimension) {
  std::vector<double> w = weights_;
  w[3] = 0;
  w[kDims / 2 + 17] = 0;
  auto index = PoseIndex::Build(lib_.features, kDims, w);
  ASSERT_TRUE(index.ok()) << index.error().message();
  for (std::size_t i = 40; i < 110; i += 5) {
    std::vector<double> q = queries_[i];
    const PoseIndex::Match before = index->Nearest(q);
    q[3] = 1e6;
    q[kDims / 2 + 17] = std::numeric_limits<double>::quiet_NaN();  // never read
    const PoseIndex::Match after = index->Nearest(q);
    EXPECT_EQ(after.frame, before.frame);
    EXPECT_EQ(after.similarity, before.similarity);
    EXPECT_EQ(index->NearestBruteForce(q).frame, before.frame);
  }

  // all weights 0: every frame is as similar as any, the first wins
  auto flat = PoseIndex::Build(lib_.features, kDims, std::vector<double>(kDims, 0.0));
  ASSERT_TRUE(flat.ok()) << flat.error().message();
  EXPECT_EQ(flat->Nearest(queries_[150]).frame, 0);
  EXPECT_EQ(flat->Nearest(queries_[150]).similarity, 0.0);
  EXPECT_EQ(flat->Nearest(queries_[150], 1234, 1500).frame, 1234);
}

TEST_F(PoseIndexTest, NearestIsThreadSafe) {
  auto index = PoseIndex::Build(lib_.features, kDims, weights_);
  ASSERT_TRUE(index.ok()) << index.error().message();
  // the near queries, each thread with its own scratch
  constexpr std::size_t kQueries = 110;
  std::vector<PoseIndex::Match> a(kQueries), b(kQueries);
  auto run = [&](std::vector<PoseIndex::Match>& out) {
    for (std::size_t i = 0; i < kQueries; ++i) out[i] = index->Nearest(queries_[i]);
  };
  std::thread other(run, std::ref(b));
  run(a);
  other.join();
  for (std::size_t i = 0; i < kQueries; ++i) {
    EXPECT_EQ(a[i].frame, b[i].frame);
    EXPECT_EQ(a[i].similarity, b[i].similarity);
  }
}

TEST(PoseIndexBuildTest, ErrorsNameTheReason) {
  const std::vector<double> features = {0, 1, 2, 3, 4, 5};  // 3 frames of 2 dims
  const std::vector<double> w = {1, 1};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::vector<double> features, weights;
    int dims, block_size;
    std::string where, why;
  };
  const std::vector<Case> cases = {
      {features, {}, 0, 16, "dims", "dims is 0, it must be at least 1"},
      {features, w, 2, 0, "block_size", "block_size is 0"},
      {features, {1, 1, 1}, 2, 16, "weights", "3 weights for 2 dims"},
      {{0, 1, 2, 3, 4}, w, 2, 16, "features", "5 values is not a multiple of dims (2)"},
      {{}, w, 2, 16, "features", "no frames"},
      {features, {1, -0.5}, 2, 16, "weights", "weight 1 is -0.5, it must be >= 0"},
      {features, {nan, 1}, 2, 16, "weights", "weight 0 is nan, it must be finite"},
      {features, {1, inf}, 2, 16, "weights", "weight 1 is inf, it must be finite"},
      {{0, 1, 2, inf, 4, 5}, w, 2, 16, "features", "feature 1 of frame 1 is inf"},
      {{0, 1, 2, 3, nan, 5}, w, 2, 16, "features", "feature 0 of frame 2 is nan"},
      {{0, 1e300, 2, 3}, {1, 1e10}, 2, 16, "features", "feature 1 of frame 0 times its weight"},
  };
  for (const Case& c : cases) {
    auto index = PoseIndex::Build(c.features, c.dims, c.weights, c.block_size);
    ASSERT_FALSE(index.ok()) << c.why;
    EXPECT_EQ(index.error().what, "cannot build the pose index");
    EXPECT_EQ(index.error().where, c.where);
    EXPECT_NE(index.error().why.find(c.why), std::string::npos) << index.error().why;
  }
}

TEST(PoseIndexBuildTest, OneFrame) {
  const std::vector<double> features = {0.5, -0.25};
  auto index = PoseIndex::Build(features, 2, std::vector<double>{2, 4});
  ASSERT_TRUE(index.ok()) << index.error().message();
  const PoseIndex::Match m = index->Nearest(std::vector<double>{0, 0});
  EXPECT_EQ(m.frame, 0);
  EXPECT_EQ(m.similarity, 2 * 0.5 + 4 * 0.25);
}

}  // namespace
}  // namespace tandem::anim
