// PCA intention recognizer (paper section 3, Eqs. 1-4).
//
// Training: each action k is one example clip Q_k, reduced to its feature track W (one w_i per
// frame, features.h). Recognition: per performance frame, for every action, the performance's
// feature vector restricted to its unconstrained effectors D is compared with the example's
// centred PCA model of the same effectors: A_k holds the first m principal components, enough to
// explain RecognizerOptions::variance_share of the variance.
//
//   u = A_k^T (w - mean)                  Eq. 1 (centred)
//   w~ = mean + A_k u                     Eqs. 2-3
//   e_t = |w - w~|^2 + min_i |u - u_i|^2  (over trace(cov_D))
//   E_t = alpha e_t + (1 - alpha) E_{t-1} Eq. 4
//
// The second term of e_t departs from the paper: the reconstruction error alone is zero for any
// point of the affine subspace, including standing still with the hands down, which lies on the
// line along which a hand-raising example varies most. Adding the distance, inside the subspace,
// to the nearest example frame u_i makes e_t the squared distance from w to the example's
// trajectory as the m-component model sees it, and gives the matched phase i for free. Dividing
// by the example's total variance over D makes scores of different actions and effector sets
// comparable. Action k is recognized when E_t < tau_k(D), the calibrated threshold; of several,
// the one with the smallest E_t / tau_k wins, once it has been the winner for
// RecognizerOptions::hold. docs/recognition.md gives the threshold rule.
//
// Usage:
//   auto model = TrainRecognizer(examples, negatives, options);      // offline
//   auto recognizer = Recognizer::Create(*model);                    // precomputes A_k per D
//   for each frame: Recognition r = recognizer->Step(track.frame(f), track.free[f]);
#pragma once

#include <array>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/core/error.h"
#include "tandem/recognition/features.h"

namespace tandem::recognition {

struct RecognizerOptions {
  double variance_share = 0.9;  // (0, 1]: share of variance the kept components explain
  double alpha = 0.3;           // alpha in Eq. 4, in (0, 1], per frame at the feature rate
  // > 0: tau_k = threshold_margin * (the 90th percentile of the example's own smoothed score when
  // replayed at other tempos); see docs/recognition.md for the whole rule
  double threshold_margin = 2.0;
  // [body heights] > 0: the smallest distance per effector tau_k allows, so that another style
  // of the same action (a hand raised 15 cm higher, a stooped head) still matches
  double tolerance = 0.25;
  // [0, 1): example frames whose squared distance from the clip's rest pose (first and last
  // frame) is below this share of the largest one are not learnt
  double distinct_share = 0.2;
  // > 0: tau_k(D) is at most this share of the smallest squared distance (over D) from a learnt
  // example frame to the rest pose, so standing still is never recognized
  double rest_share = 0.8;
  // (0, 1]: tau_k(D) is at most this share of the lowest score a negative reaches with free set
  // D, because a negative not seen in training comes closer than the ones that were (0.6: chosen
  // by leave-one-negative-out validation on the training set, docs/recognition.md)
  double negative_share = 0.6;
  // [s] >= 0: an action is reported once it has been the best match under its threshold for
  // this long without a break (one frame at least), so a resemblance of a frame or two is not an
  // onset; it delays every detection by as much
  double hold = 0.2;

  [[nodiscard]] bool Validate() const;
};

// One example clip of an action: its name, the whole clip's feature track and the frames
// [first, last] that show the action (last = -1: to the end). The clip's first and last frames
// are taken as the rest pose the action starts from and returns to.
struct ActionExample {
  std::string name;
  FeatureTrack track;
  int first = 0;
  int last = -1;
};

// A trained action: the example's features and its thresholds. Mean, covariance and components
// are recomputed from the example when a Recognizer is created (they are a pure function of it).
struct ActionModel {
  std::string name;
  int source_frames = 0;  // frames of the example clip (after trimming)
  // [s] time in the example's BVH of its frame 0 (the action part's first frame), and [Hz] the
  // feature rate: example frame i is at clip time start_time + i / frame_rate, where q_exp is
  double start_time = 0;
  double frame_rate = 30.0;
  int num_frames = 0;                         // n, distinctive frames kept (see TrainRecognizer)
  std::vector<double> example;                // (n x kFeatureSize) W, the kept frames' w_i
  std::vector<EffectorMask> free;             // (n) the example's own D_i (informational)
  std::vector<int> frames;                    // (n) index of each kept frame in the example clip
  std::array<double, kNumMasks> threshold{};  // tau_k per effector set D (index = mask); 0: D
                                              // cannot be used for this action (empty set)

  // [s] the time in the example's BVH of example frame `frame` (Recognition::example_frame):
  // where q_exp is
  double ExampleTime(int frame) const { return start_time + frame / frame_rate; }
};

struct RecognizerModel {
  FeatureOptions features;
  RecognizerOptions options;
  std::vector<ActionModel> actions;
};

// The index of the action called `name` in the model, or -1.
int FindAction(const RecognizerModel& model, std::string_view name);
// The model's action names, comma-separated ("none" if it has none), for errors that say what a
// model offers.
std::string ActionNames(const RecognizerModel& model);

// Trains one model per example (names must be unique and non-empty, each track >= 3 frames;
// otherwise an Error naming the action). `negatives` are tracks known to contain none of the
// actions (locomotion, standing still, the trimmed-off parts of the examples); they may be
// empty. Example frames close to the clip's own first or last frame (the rest pose) are
// dropped: they show no action (docs/recognition.md). Each threshold is raised, if needed, so
// that the example itself is recognized, and lowered, if possible, to negative_share of the
// lowest level a negative reaches when the recognizer runs over it (its own free sets and their
// supersets, smoothed, over full hold windows), so that no negative is recognized
// (docs/recognition.md). Costs about 32 recognizer passes over every negative per action.
Result<RecognizerModel> TrainRecognizer(std::span<const ActionExample> examples,
                                        std::span<const FeatureTrack> negatives,
                                        const FeatureOptions& features,
                                        const RecognizerOptions& options);

// What the recognizer says about one performance frame.
struct Recognition {
  int action = -1;        // index into RecognizerModel::actions, -1: none recognized
  double confidence = 0;  // [0, 1] 1 - E_t / tau_k of the recognized action, 0 if none
  double phase = 0;       // [0, 1] matched example frame / (n - 1): where in the example
  int example_frame = 0;  // the matched example frame i (q_exp is the example at that frame)
};

// The runtime recognizer: the per-effector-set PCA models of every action, and E_t.
class Recognizer {
 public:
  // Precomputes the components of every action for every effector set. Fails on a model whose
  // arrays disagree in size (a model read from a file).
  static Result<Recognizer> Create(const RecognizerModel& model);

  Recognizer(Recognizer&&) noexcept;
  Recognizer& operator=(Recognizer&&) noexcept;
  ~Recognizer();

  // One performance frame: w (kFeatureSize) and its unconstrained effectors D.
  Recognition Step(std::span<const double> w, EffectorMask free);
  // Forgets E_t (a new performance).
  void Reset();

  int num_actions() const;
  // E_t / tau_k(D) per action after the last Step (< 1: recognized), (num_actions).
  std::span<const double> score_ratios() const;
  // Components kept for action k and effector set D (m).
  int num_components(int action, EffectorMask free) const;

 private:
  struct Impl;
  explicit Recognizer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Runs a recognizer (this one or the DTW baseline, dtw.h) over a whole track from a reset
// state: one Recognition per frame.
template <class AnyRecognizer>
std::vector<Recognition> RecognizeTrack(AnyRecognizer& recognizer, const FeatureTrack& track) {
  recognizer.Reset();
  std::vector<Recognition> out;
  out.reserve(static_cast<std::size_t>(track.num_frames));
  for (int f = 0; f < track.num_frames; ++f) {
    out.push_back(recognizer.Step(track.frame(f), track.free[f]));
  }
  return out;
}

}  // namespace tandem::recognition
