#include "tandem/anim/pose_index.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "tandem/core/assert.h"

namespace tandem::anim {
namespace {

// Frames (and boxes) are summed 8 at a time, one SIMD lane each: every frame's sum runs over the
// dimensions in one order, sum += |x_n - f_n|, whichever function computes it. Rounding is
// monotone, so a box bound (each of its terms <= the frame's) never exceeds the sum of a frame in
// the box, a partial sum never exceeds the full one, and Nearest, the scan and Similarity agree
// to the bit. Summing across frames rather than across one frame's dimensions is also what lets
// SIMD add 8 sums at once without reordering any of them, with no branch per frame. The tree's
// fanout is the same 8, so expanding a node is one tile of bounds.
constexpr int kTile = 8;
// Dimensions between two checks of a tile's partial sums against the best.
constexpr int kChunk = 16;

// Two lanes of doubles: SSE2 (every x86-64) or a plain pair with the same element-wise results.
// Eigen's fixed-size arrays did as well at -O3, but their expression templates are not inlined
// at -O0, which made the debug (ASan) tests 6 times slower; these always are.
#if defined(__SSE2__)
using Pack = __m128d;
[[gnu::always_inline]] inline Pack Load(const double* p) { return _mm_loadu_pd(p); }
[[gnu::always_inline]] inline Pack Splat(double v) { return _mm_set1_pd(v); }
[[gnu::always_inline]] inline Pack Add(Pack a, Pack b) { return _mm_add_pd(a, b); }
[[gnu::always_inline]] inline Pack Sub(Pack a, Pack b) { return _mm_sub_pd(a, b); }
[[gnu::always_inline]] inline Pack Max(Pack a, Pack b) { return _mm_max_pd(a, b); }
[[gnu::always_inline]] inline Pack Min(Pack a, Pack b) { return _mm_min_pd(a, b); }
[[gnu::always_inline]] inline Pack Abs(Pack a) { return _mm_andnot_pd(_mm_set1_pd(-0.0), a); }
[[gnu::always_inline]] inline void Store(Pack a, double* p) { _mm_storeu_pd(p, a); }
[[gnu::always_inline]] inline double Least(Pack a) {
  return _mm_cvtsd_f64(_mm_min_sd(a, _mm_unpackhi_pd(a, a)));
}
#else
struct Pack {
  double v[2];
};
inline Pack Load(const double* p) { return {{p[0], p[1]}}; }
inline Pack Splat(double v) { return {{v, v}}; }
inline Pack Add(Pack a, Pack b) { return {{a.v[0] + b.v[0], a.v[1] + b.v[1]}}; }
inline Pack Sub(Pack a, Pack b) { return {{a.v[0] - b.v[0], a.v[1] - b.v[1]}}; }
inline Pack Max(Pack a, Pack b) {
  return {{a.v[0] > b.v[0] ? a.v[0] : b.v[0], a.v[1] > b.v[1] ? a.v[1] : b.v[1]}};
}
inline Pack Min(Pack a, Pack b) {
  return {{a.v[0] < b.v[0] ? a.v[0] : b.v[0], a.v[1] < b.v[1] ? a.v[1] : b.v[1]}};
}
inline Pack Abs(Pack a) { return {{std::fabs(a.v[0]), std::fabs(a.v[1])}}; }
inline void Store(Pack a, double* p) { p[0] = a.v[0], p[1] = a.v[1]; }
inline double Least(Pack a) { return a.v[0] < a.v[1] ? a.v[0] : a.v[1]; }
#endif
constexpr int kPacks = kTile / 2;
static_assert(kPacks == 4, "TileSums takes the least of 4 packs");

// The sums of a tile's lanes (lanes not wanted start at +inf).
struct Lanes {
  double v[kTile];
};

// acc += term(n, k) for n = 0 .. num_dims - 1, in that order (term(n, k): pack k of the terms of
// dimension n). With `abandon`, stops and returns false once every lane exceeds `limit`.
template <typename Term>
inline bool TileSums(int num_dims, bool abandon, double limit, Lanes& lanes, Term term) {
  Pack acc[kPacks];  // locals, so they stay in registers
  for (int k = 0; k < kPacks; ++k) acc[k] = Load(lanes.v + 2 * k);
  for (int n = 0; n < num_dims;) {
    for (const int end = std::min(n + kChunk, num_dims); n < end; ++n) {
      for (int k = 0; k < kPacks; ++k) acc[k] = Add(acc[k], term(n, k));
    }
    if (abandon && Least(Min(Min(acc[0], acc[1]), Min(acc[2], acc[3]))) > limit) return false;
  }
  for (int k = 0; k < kPacks; ++k) Store(acc[k], lanes.v + 2 * k);
  return true;
}

// A node of the search waiting in the heap. `first` is its first frame inside the searched range:
// every frame it holds has an index >= first and a similarity >= bound.
struct Entry {
  double bound;
  int first;
  int level;
  int node;
};

// Heap order: least bound on top, then lowest frame (reaches the lowest index of a tie first).
bool After(const Entry& a, const Entry& b) {
  return a.bound > b.bound || (a.bound == b.bound && a.first > b.first);
}

// Nearest is const and called from several threads (one character each), so its buffers are per
// thread rather than mutable members; they keep their capacity, so a query allocates nothing
// after a thread's first.
struct Scratch {
  std::vector<double> query;  // (active dims) the weighted query
  std::vector<Entry> heap;
};

Scratch& ThreadScratch() {
  thread_local Scratch scratch;
  return scratch;
}

Error BuildError(std::string where, std::string why) {
  return Error{"cannot build the pose index", std::move(where), std::move(why)};
}

// Index of the value of dimension n of item i (frame or node) in tiles of kTile items with
// `stride` values per dimension.
std::size_t TileIndex(int i, int n, int num_dims, int stride) {
  return (static_cast<std::size_t>(i / kTile) * num_dims + n) * stride + i % kTile;
}

}  // namespace

Result<PoseIndex> PoseIndex::Build(std::span<const double> features, int dims,
                                   std::span<const double> weights, int block_size) {
  if (dims < 1) return BuildError("dims", fmt::format("dims is {}, it must be at least 1", dims));
  if (block_size < 1) {
    return BuildError("block_size",
                      fmt::format("block_size is {}, it must be at least 1", block_size));
  }
  if (weights.size() != static_cast<std::size_t>(dims)) {
    return BuildError("weights", fmt::format("{} weights for {} dims: there must be one a dim",
                                             weights.size(), dims));
  }
  if (features.size() % dims != 0) {
    return BuildError(
        "features", fmt::format("{} values is not a multiple of dims ({})", features.size(), dims));
  }
  if (features.empty()) return BuildError("features", "no frames");
  if (features.size() / dims > static_cast<std::size_t>(std::numeric_limits<int>::max() / 2)) {
    return BuildError("features",
                      fmt::format("{} frames, more than {} (frame indices are ints)",
                                  features.size() / dims, std::numeric_limits<int>::max() / 2));
  }
  for (int d = 0; d < dims; ++d) {
    if (!std::isfinite(weights[d])) {
      return BuildError("weights",
                        fmt::format("weight {} is {}, it must be finite", d, weights[d]));
    }
    if (weights[d] < 0) {
      return BuildError("weights", fmt::format("weight {} is {}, it must be >= 0", d, weights[d]));
    }
  }
  const int nf = static_cast<int>(features.size() / dims);
  for (int f = 0; f < nf; ++f) {
    for (int d = 0; d < dims; ++d) {
      const double v = features[static_cast<std::size_t>(f) * dims + d];
      if (!std::isfinite(v)) {
        return BuildError("features",
                          fmt::format("feature {} of frame {} is {}, it must be finite", d, f, v));
      }
      if (!std::isfinite(v * weights[d])) {
        return BuildError("features",
                          fmt::format("feature {} of frame {} times its weight overflows", d, f));
      }
    }
  }

  PoseIndex index;
  index.dims_ = dims;
  index.block_size_ = block_size;
  index.num_frames_ = nf;
  // A dimension of weight 0 adds 0 to every s_i: left out, it costs no query any time. The others
  // go by decreasing spread (standard deviation of the weighted feature over the library), so
  // that the partial sums of frames far from the query grow fast and are abandoned early.
  std::vector<int> active;
  std::vector<double> spread;
  for (int d = 0; d < dims; ++d) {
    if (weights[d] == 0) continue;
    double mean = 0, square = 0;
    for (int f = 0; f < nf; ++f) mean += features[static_cast<std::size_t>(f) * dims + d];
    mean /= nf;
    for (int f = 0; f < nf; ++f) {
      const double e = features[static_cast<std::size_t>(f) * dims + d] - mean;
      square += e * e;
    }
    active.push_back(d);
    spread.push_back(weights[d] * std::sqrt(square / nf));
  }
  std::vector<int> order(active.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return spread[a] > spread[b]; });
  for (const int a : order) {
    index.active_.push_back(active[a]);
    index.weights_.push_back(weights[active[a]]);
  }
  const int na = static_cast<int>(index.active_.size());

  // the weighted features, tiled; zeros in the last tile's unused lanes are never read as frames
  index.features_.assign(static_cast<std::size_t>((nf - 1) / kTile + 1) * na * kTile, 0.0);
  auto weighted = [&](int f, int n) {
    return index.weights_[n] * features[static_cast<std::size_t>(f) * dims + index.active_[n]];
  };
  for (int f = 0; f < nf; ++f) {
    for (int n = 0; n < na; ++n) index.features_[TileIndex(f, n, na, kTile)] = weighted(f, n);
  }

  // level 0: the box of each block's frames
  auto new_level = [na](int frames_per_node, int num_nodes) {
    Level level;
    level.frames_per_node = frames_per_node;
    level.num_nodes = num_nodes;
    level.boxes.assign(static_cast<std::size_t>((num_nodes - 1) / kTile + 1) * na * 2 * kTile, 0.0);
    return level;
  };
  Level blocks = new_level(block_size, (nf - 1) / block_size + 1);
  for (int b = 0; b < blocks.num_nodes; ++b) {
    const int first = b * block_size;
    const int end = std::min(first + block_size, nf);
    for (int n = 0; n < na; ++n) {
      double lo = weighted(first, n), hi = lo;
      for (int f = first + 1; f < end; ++f) {
        lo = std::min(lo, weighted(f, n));
        hi = std::max(hi, weighted(f, n));
      }
      const std::size_t k = TileIndex(b, n, na, 2 * kTile);
      blocks.boxes[k] = lo;
      blocks.boxes[k + kTile] = hi;
    }
  }
  index.levels_.push_back(std::move(blocks));
  // the levels above: node u is the box of the tile u below, until one tile holds a level
  while (index.levels_.back().num_nodes > kTile) {
    const Level& below = index.levels_.back();
    Level up = new_level(below.frames_per_node * kTile, (below.num_nodes - 1) / kTile + 1);
    for (int u = 0; u < up.num_nodes; ++u) {
      const int count = std::min(kTile, below.num_nodes - u * kTile);
      for (int n = 0; n < na; ++n) {
        const double* child = below.boxes.data() + TileIndex(u * kTile, n, na, 2 * kTile);
        const std::size_t k = TileIndex(u, n, na, 2 * kTile);
        up.boxes[k] = *std::min_element(child, child + count);
        up.boxes[k + kTile] = *std::max_element(child + kTile, child + kTile + count);
      }
    }
    index.levels_.push_back(std::move(up));
  }
  return index;
}

const double* PoseIndex::WeightQuery(std::span<const double> query) const {
  TANDEM_ASSERT(query.size() == static_cast<std::size_t>(dims_), "query size must equal dims");
  std::vector<double>& x = ThreadScratch().query;
  x.resize(active_.size());
  for (std::size_t n = 0; n < active_.size(); ++n) {
    x[n] = weights_[n] * query[active_[n]];
    TANDEM_ASSERT(std::isfinite(x[n]), "query values must be finite where the weight is not 0");
  }
  return x.data();
}

void PoseIndex::ScanFrames(const double* x, int begin, int end, bool abandon, Match& best) const {
  const int na = static_cast<int>(active_.size());
  const double inf = std::numeric_limits<double>::infinity();
  for (int t = begin / kTile; t * kTile < end; ++t) {
    const int first = t * kTile;
    Lanes acc;
    for (int j = 0; j < kTile; ++j) acc.v[j] = first + j >= begin && first + j < end ? 0.0 : inf;
    const double* tile = features_.data() + static_cast<std::size_t>(t) * na * kTile;
    const bool complete = TileSums(
        na, abandon && best.frame >= 0, best.similarity, acc,
        [&](int n, int k) { return Abs(Sub(Splat(x[n]), Load(tile + n * kTile + 2 * k))); });
    if (!complete) continue;  // every frame of the tile is worse than the best
    for (int j = 0; j < kTile; ++j) {
      const int f = first + j;
      if (f < begin || f >= end) continue;
      if (best.frame < 0 || acc.v[j] < best.similarity ||
          (acc.v[j] == best.similarity && f < best.frame)) {
        best = Match{.frame = f, .similarity = acc.v[j]};
      }
    }
  }
}

PoseIndex::Match PoseIndex::Nearest(std::span<const double> query) const {
  return Nearest(query, 0, num_frames_);
}

PoseIndex::Match PoseIndex::Nearest(std::span<const double> query, int begin, int end) const {
  TANDEM_ASSERT(0 <= begin && begin <= end && end <= num_frames_, "range out of the library");
  Match best;
  if (begin == end) return best;
  const double* x = WeightQuery(query);
  const int na = static_cast<int>(active_.size());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<Entry>& heap = ThreadScratch().heap;
  heap.clear();

  // A node can hold the answer unless its bound exceeds the best, or equals it and all its frames
  // come after the best's (a tie goes to the lowest index).
  auto can_win = [&best](double bound, int first) {
    return best.frame < 0 || bound < best.similarity ||
           (bound == best.similarity && first < best.frame);
  };
  // Bounds the nodes of tile `tile` of `level` (the children of node `tile` of the level above)
  // that are in [begin, end), and pushes or scans those that can win.
  auto push_tile = [&](int level, int tile) {
    const Level& l = levels_[level];
    const int first_node = tile * kTile;
    bool in_range[kTile];
    Lanes acc;
    for (int j = 0; j < kTile; ++j) {
      const std::int64_t node = first_node + j;
      in_range[j] = node < l.num_nodes && node * l.frames_per_node < end &&
                    (node + 1) * l.frames_per_node > begin;
      acc.v[j] = in_range[j] ? 0.0 : inf;
    }
    const double* box = l.boxes.data() + static_cast<std::size_t>(tile) * na * 2 * kTile;
    // the distance from x to the box, per dimension: 0 inside, else to the nearer face
    const bool complete = TileSums(na, best.frame >= 0, best.similarity, acc, [&](int n, int k) {
      const double* lo = box + n * 2 * kTile + 2 * k;
      const Pack xn = Splat(x[n]);
      return Max(Max(Sub(Load(lo), xn), Sub(xn, Load(lo + kTile))), Splat(0.0));
    });
    if (!complete) return;  // all beyond the best
    // Nodes above the blocks wait in the heap; blocks are scanned at once, in order of bound. A
    // heap entry per block cost a fifth to a third more time on queries far from the library
    // (nothing pruned, every block pushed and popped) with blocks of 16 to 8 frames.
    Entry blocks[kTile];
    int num_blocks = 0;
    for (int j = 0; j < kTile; ++j) {
      if (!in_range[j]) continue;
      const int node = first_node + j;
      const int first = std::max(node * l.frames_per_node, begin);
      if (!can_win(acc.v[j], first)) continue;
      const Entry e{.bound = acc.v[j], .first = first, .level = level, .node = node};
      if (level > 0) {
        heap.push_back(e);
        std::push_heap(heap.begin(), heap.end(), After);
      } else {
        int k = num_blocks++;
        for (; k > 0 && After(blocks[k - 1], e); --k) blocks[k] = blocks[k - 1];
        blocks[k] = e;
      }
    }
    for (int k = 0; k < num_blocks; ++k) {
      const Entry& e = blocks[k];
      if (!can_win(e.bound, e.first)) break;  // and so do the blocks after it
      const std::int64_t block_end = (static_cast<std::int64_t>(e.node) + 1) * block_size_;
      ScanFrames(x, e.first, static_cast<int>(std::min<std::int64_t>(block_end, end)), true, best);
    }
  };

  push_tile(static_cast<int>(levels_.size()) - 1, 0);
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), After);
    const Entry e = heap.back();
    heap.pop_back();
    if (!can_win(e.bound, e.first)) {
      // the heap's others have bounds >= this one, and their children's boxes lie in theirs:
      // once a bound exceeds the best, nothing left can win
      if (e.bound > best.similarity) break;
      continue;
    }
    push_tile(e.level - 1, e.node);
  }
  return best;
}

PoseIndex::Match PoseIndex::NearestBruteForce(std::span<const double> query) const {
  Match best;
  ScanFrames(WeightQuery(query), 0, num_frames_, false, best);
  return best;
}

double PoseIndex::Similarity(std::span<const double> query, int frame) const {
  TANDEM_ASSERT(0 <= frame && frame < num_frames_, "frame index out of range");
  const double* x = WeightQuery(query);
  const int na = static_cast<int>(active_.size());
  double s = 0;
  for (int n = 0; n < na; ++n) s += std::fabs(x[n] - features_[TileIndex(frame, n, na, kTile)]);
  return s;
}

}  // namespace tandem::anim
