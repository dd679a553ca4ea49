// Nearest frame of a clip library by Eq. 1's weighted L1 distance (paper section 2.3):
//
//   s_i = sum_n w_n |q_n - q_in| + sum_m w'_m |v_m - v_im|
//
// The caller flattens each frame's positions and velocities into one row of doubles (any layout,
// the same for every frame and for the query) and gives one weight per column:
//
//   auto index = PoseIndex::Build(features, dims, weights);  // features: (num_frames x dims)
//   if (!index.ok()) return index.error();
//   const PoseIndex::Match m = index->Nearest(state);         // state: (dims)
//   if (m.similarity < threshold) BidForControl(m.frame);
//
// Nearest gives exactly what a linear scan gives (same frame, same similarity, bit for bit), but
// visits a small part of the library when the query is near it: a library is made of clips whose
// consecutive frames are close, so the per-dimension box of a block of consecutive frames bounds
// the similarity of every frame in it from below, and most blocks are pruned by their bound.
#pragma once

#include <limits>
#include <span>
#include <vector>

#include "tandem/core/error.h"

namespace tandem::anim {

class PoseIndex {
 public:
  struct Match {
    int frame = -1;  // -1 when no frame was searched (an empty range)
    double similarity = std::numeric_limits<double>::infinity();  // s_frame
  };

  // features: (num_frames x dims), row-major (frame after frame); weights: (dims), each >= 0 and
  // finite (a weight of 0 leaves its dimension out, the query's value there is never read).
  // block_size: frames per block of the search, >= 1; multiples of 8 waste nothing (frames are
  // summed 8 at a time). 32 (about 1 s at 30 Hz) did best on benchmarks/similarity_bench's mix of
  // queries near and far from a 10 000-frame library: smaller blocks prune near queries slightly
  // better, larger ones cost less on far queries, where nothing can be pruned.
  // Errors for dims < 1, features.size() not a multiple of dims, no frames, weights.size() !=
  // dims, negative or non-finite weights, non-finite features and block_size < 1.
  static Result<PoseIndex> Build(std::span<const double> features, int dims,
                                 std::span<const double> weights, int block_size = 32);

  // The frame with the least s_i (ties: the lowest index), by branch and bound. Blocks of
  // block_size consecutive frames keep the per-dimension min/max box of their weighted features,
  // whose lower bound sum_n max(0, lo_n - x_n, x_n - hi_n) holds for every frame in the block; a
  // tree of boxes over the blocks (8 children a node) saves computing every block's bound. The
  // nodes are expanded in order of bound (best first), the blocks of a node in order of bound, and
  // a node or block is pruned once its bound exceeds the best similarity found; in a block the
  // sums of each 8 frames are abandoned once they all exceed the best. query: (dims), finite where
  // the weight is not 0 (asserted). Thread-safe (the scratch is per thread).
  Match Nearest(std::span<const double> query) const;
  // Restricted to frames in [begin, end), e.g. one clip of the library; 0 <= begin <= end <=
  // num_frames (asserted). Same result as a scan of that range; Match{} for an empty range.
  Match Nearest(std::span<const double> query, int begin, int end) const;
  // The linear scan over every frame, without early abandoning (the reference for the tests and
  // the benchmark's comparison).
  Match NearestBruteForce(std::span<const double> query) const;

  // s_frame for the query. It is computed as sum_n |w_n q_n - w_n q_in| (the features are stored
  // pre-weighted), which equals Eq. 1 up to rounding and is what Nearest compares.
  double Similarity(std::span<const double> query, int frame) const;

  int num_frames() const { return num_frames_; }
  int dims() const { return dims_; }
  int block_size() const { return block_size_; }

 private:
  // One level of the tree of boxes. Level 0's nodes are the blocks; node i of level l + 1 covers
  // nodes [8 i, 8 i + 8) of level l, which are one tile of 8.
  struct Level {
    int frames_per_node = 0;
    int num_nodes = 0;
    // tiles of 8 nodes, per active dimension the 8 nodes' lo then their 8 hi:
    // (ceil(num_nodes / 8) x active dims x 16)
    std::vector<double> boxes;
  };

  PoseIndex() = default;

  // The query's weighted active dimensions, in the calling thread's scratch.
  const double* WeightQuery(std::span<const double> query) const;
  // Scans frames [begin, end), keeping the least s (ties: lowest index) in `best`; with
  // `abandon`, a tile of 8 frames is left as soon as all its partial sums exceed the best.
  void ScanFrames(const double* x, int begin, int end, bool abandon, Match& best) const;

  int num_frames_ = 0;
  int dims_ = 0;
  int block_size_ = 0;
  // (active dims) the dimensions whose weight is not 0, the most spread first (the sums of far
  // frames then pass the best sooner), and their weights
  std::vector<int> active_;
  std::vector<double> weights_;
  // the weighted features in tiles of 8 frames, per active dimension the 8 frames' values:
  // (ceil(num_frames / 8) x active dims x 8); the last tile padded with zeros
  std::vector<double> features_;
  std::vector<Level> levels_;  // the blocks first, the root level (<= 8 nodes, one tile) last
};

}  // namespace tandem::anim
