#include "tandem/recognition/recognizer.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <set>

#include "internal/hold.h"
#include "tandem/core/assert.h"

namespace tandem::recognition {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// tempos at which the example is replayed to calibrate tau_k (see docs/recognition.md)
constexpr double kCalibrationTempos[] = {0.7, 1.4};
constexpr double kCalibrationPercentile = 0.9;

// The feature indices of the effectors in D.
std::vector<int> IndicesOf(EffectorMask free) {
  std::vector<int> idx;
  for (int e = 0; e < kNumEffectors; ++e) {
    if (!(free & (1u << e))) continue;
    for (int i = 0; i < kValuesPerEffector; ++i) idx.push_back(e * kValuesPerEffector + i);
  }
  return idx;
}

// The PCA model of one action restricted to one effector set D.
struct Subspace {
  std::vector<int> idx;    // (d) feature indices of D
  Eigen::VectorXd mean;    // (d) mean of the example's w_D
  Eigen::MatrixXd basis;   // (d x m) A_k: the first m principal components
  Eigen::MatrixXd coords;  // (m x n) u_i = A_k^T (w_i - mean), one column per example frame
  double trace = 0;        // total variance of the example over D
  double threshold = 0;    // tau_k(D)

  int dim() const { return static_cast<int>(idx.size()); }
};

// Builds the centred PCA of an example over D (Eq. 1's A_k).
Subspace BuildSubspace(const ActionModel& action, EffectorMask free, double variance_share) {
  Subspace s;
  s.idx = IndicesOf(free);
  const int d = s.dim();
  const int n = action.num_frames;
  Eigen::MatrixXd w(d, n);
  for (int f = 0; f < n; ++f) {
    for (int i = 0; i < d; ++i) w(i, f) = action.example[f * kFeatureSize + s.idx[i]];
  }
  s.mean = w.rowwise().mean();
  const Eigen::MatrixXd centred = w.colwise() - s.mean;
  const Eigen::MatrixXd covariance = centred * centred.transpose() / n;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(covariance);
  // eigenvalues ascending: keep the largest until their sum reaches the share of the trace
  const Eigen::VectorXd values = eigen.eigenvalues().cwiseMax(0.0);
  s.trace = values.sum();
  int m = 0;
  double kept = 0;
  while (m < d && (m == 0 || kept < variance_share * s.trace)) {
    kept += values[d - 1 - m];
    ++m;
  }
  s.basis.resize(d, m);
  for (int c = 0; c < m; ++c) s.basis.col(c) = eigen.eigenvectors().col(d - 1 - c);
  s.coords = s.basis.transpose() * centred;
  // an example that does not move at all has no scale: any tiny trace keeps scores finite
  s.trace = std::max(s.trace, 1e-12);
  s.threshold = action.threshold[free];
  return s;
}

// e_t of one frame against one subspace (before smoothing); `example_frame` gets the nearest i.
double FrameError(const Subspace& s, std::span<const double> w, Eigen::VectorXd& centred,
                  Eigen::VectorXd& u, int* example_frame) {
  // buffers are sized for the largest effector set; D uses their heads
  const int d = s.dim();
  const int m = static_cast<int>(s.basis.cols());
  for (int i = 0; i < d; ++i) centred[i] = w[s.idx[i]] - s.mean[i];
  u.head(m).noalias() = s.basis.transpose() * centred.head(d);  // Eq. 1
  // |w - w~|^2 with w~ = mean + A u (Eq. 3): A has orthonormal columns
  const double residual = std::max(0.0, centred.head(d).squaredNorm() - u.head(m).squaredNorm());
  // nearest example frame in the subspace: the matched phase
  double best = kInf;
  int best_frame = 0;
  const int n = static_cast<int>(s.coords.cols());
  const double* c = s.coords.data();
  for (int f = 0; f < n; ++f, c += m) {
    double dist = 0;
    for (int k = 0; k < m; ++k) {
      const double diff = u[k] - c[k];
      dist += diff * diff;
    }
    if (dist < best) {
      best = dist;
      best_frame = f;
    }
  }
  *example_frame = best_frame;
  return residual + best;
}

// Smoothed errors E_t (Eq. 4) of a whole track against one subspace, features taken over D
// regardless of the track's own contact states.
std::vector<double> SmoothedErrors(const Subspace& s, const FeatureTrack& track, double alpha) {
  Eigen::VectorXd centred(s.dim());
  Eigen::VectorXd u(s.basis.cols());
  std::vector<double> out(track.num_frames);
  double smoothed = 0;
  for (int f = 0; f < track.num_frames; ++f) {
    int frame = 0;
    const double e = FrameError(s, track.frame(f), centred, u, &frame);
    smoothed = f == 0 ? e : alpha * e + (1 - alpha) * smoothed;
    out[f] = smoothed;
  }
  return out;
}

// The example replayed at another tempo: positions interpolated in time, velocities interpolated
// and multiplied by the tempo (a faster performance of the same path moves faster).
FeatureTrack Retimed(const FeatureTrack& track, double tempo) {
  FeatureTrack out = track;
  const int n = std::max(2, static_cast<int>(std::lround((track.num_frames - 1) / tempo)) + 1);
  out.num_frames = n;
  out.values.assign(static_cast<std::size_t>(n) * kFeatureSize, 0.0);
  out.free.assign(n, kAllEffectors);
  for (int f = 0; f < n; ++f) {
    const double src = std::min<double>(f * tempo, track.num_frames - 1);
    const int a = static_cast<int>(std::floor(src));
    const int b = std::min(a + 1, track.num_frames - 1);
    const double t = src - a;
    for (int i = 0; i < kFeatureSize; ++i) {
      double v =
          (1 - t) * track.values[a * kFeatureSize + i] + t * track.values[b * kFeatureSize + i];
      if (i % kValuesPerEffector >= 3) v *= tempo;
      out.values[static_cast<std::size_t>(f) * kFeatureSize + i] = v;
    }
    out.free[f] = track.free[a];
  }
  return out;
}

int HoldFrames(const RecognizerOptions& options, const FeatureOptions& features) {
  return std::max(1, static_cast<int>(std::lround(options.hold * features.frame_rate)));
}

// Lowers level[D] to what a negative track scores as the recognizer would score it: each frame
// against the subspace of its free set, smoothed across frames (Eq. 4), and, since an action is
// only reported after being under its threshold for `hold_frames` frames in a row, the largest
// E_t of the hold window ending at each frame. The free set is the frame's own D_t, and also
// every superset of it (D_t | X for each fixed X): a negative seen with more effectors free (a
// foot the contact detector misses on another floor) must not pass either. A threshold below
// level[D] lets no hold window ending with free set D pass (a window whose frames have other free
// sets too is charged to its last frame's set: an approximation of the per-frame rule).
void NegativeLevels(const std::vector<Subspace>& subspaces, const FeatureTrack& track, double alpha,
                    int hold_frames, std::array<double, kNumMasks>& level) {
  Eigen::VectorXd centred(kFeatureSize);
  Eigen::VectorXd u(kFeatureSize);
  std::vector<double> smoothed;
  smoothed.reserve(track.num_frames);
  std::vector<EffectorMask> masks;
  masks.reserve(track.num_frames);
  for (int extra = 0; extra < kNumMasks; ++extra) {
    smoothed.clear();
    masks.clear();
    double e_prev = 0;
    for (int f = 0; f < track.num_frames; ++f) {
      const EffectorMask own = track.free[f] & kAllEffectors;
      if (own == 0) continue;  // the recognizer skips such frames and keeps E_t
      const EffectorMask free = own | static_cast<EffectorMask>(extra);
      int frame = 0;
      const double e = FrameError(subspaces[free], track.frame(f), centred, u, &frame);
      e_prev = smoothed.empty() ? e : alpha * e + (1 - alpha) * e_prev;
      smoothed.push_back(e_prev);
      masks.push_back(free);
    }
    // a recognizer started at the track's first frame needs hold_frames frames to report, so
    // only full windows count (a track shorter than that: the whole track)
    const int n = static_cast<int>(smoothed.size());
    const int hold = std::min(hold_frames, n);
    for (int f = hold - 1; f < n; ++f) {
      double window = 0;
      for (int g = f - hold + 1; g <= f; ++g) window = std::max(window, smoothed[g]);
      level[masks[f]] = std::min(level[masks[f]], window);
    }
  }
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  const std::size_t k = std::min(values.size() - 1, static_cast<std::size_t>(p * values.size()));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

}  // namespace

bool RecognizerOptions::Validate() const {
  return variance_share > 0 && variance_share <= 1 && alpha > 0 && alpha <= 1 &&
         threshold_margin > 0 && tolerance > 0 && distinct_share >= 0 && distinct_share < 1 &&
         rest_share > 0 && negative_share > 0 && negative_share <= 1 && hold >= 0 &&
         std::isfinite(hold);
}

Result<RecognizerModel> TrainRecognizer(std::span<const ActionExample> examples,
                                        std::span<const FeatureTrack> negatives,
                                        const FeatureOptions& features,
                                        const RecognizerOptions& options) {
  TANDEM_ASSERT(features.Validate() && options.Validate(), "invalid recognizer options");
  const std::string what = "cannot train recognizer";
  RecognizerModel model{features, options, {}};
  std::set<std::string> names;
  for (const ActionExample& ex : examples) {
    if (ex.name.empty()) return Error{what, "action", "an action has an empty name"};
    if (!names.insert(ex.name).second) {
      return Error{what, ex.name, "two actions are named '" + ex.name + "'"};
    }
    if (ex.last >= 0 ? ex.last - ex.first + 1 < 3 : ex.track.num_frames - ex.first < 3) {
      return Error{what, ex.name,
                   "the example's action part is shorter than 3 frames at the recognition rate"};
    }
    ActionModel action;
    action.name = ex.name;
    // keep only the distinctive frames: an example frame close to the pose the clip starts or
    // ends in looks like not acting at all, so it cannot be evidence of the action. "Close" is
    // relative, a share of the largest squared distance from those rest poses over the action, so
    // a small gesture keeps its peak as a large one does. This removes the rest pose an action
    // starts from and returns to, which standing still would otherwise match.
    const FeatureTrack& track = ex.track;
    const int first = std::clamp(ex.first, 0, track.num_frames - 1);
    const int last =
        ex.last < 0 ? track.num_frames - 1 : std::clamp(ex.last, first, track.num_frames - 1);
    const auto distance = [](std::span<const double> a, std::span<const double> b) {
      double d = 0;
      for (int i = 0; i < kFeatureSize; ++i) d += (a[i] - b[i]) * (a[i] - b[i]);
      return d;
    };
    std::vector<double> from_rest(last - first + 1);
    for (int f = first; f <= last; ++f) {
      from_rest[f - first] = std::min(distance(track.frame(f), track.frame(0)),
                                      distance(track.frame(f), track.frame(track.num_frames - 1)));
    }
    const double far = *std::max_element(from_rest.begin(), from_rest.end());
    for (int f = first; f <= last; ++f) {
      if (from_rest[f - first] < options.distinct_share * far) continue;
      const auto w = track.frame(f);
      action.example.insert(action.example.end(), w.begin(), w.end());
      action.free.push_back(track.free[f]);
      action.frames.push_back(f - first);
    }
    action.source_frames = last - first + 1;
    action.start_time = track.start_time + first / track.frame_rate;
    action.frame_rate = track.frame_rate;
    action.num_frames = static_cast<int>(action.frames.size());
    if (action.num_frames < 3) {
      return Error{what, ex.name,
                   "only " + std::to_string(action.num_frames) +
                       " frames of the example differ from its rest pose; it needs at least 3"};
    }
    const auto rest0 = track.frame(0);
    const auto rest1 = track.frame(track.num_frames - 1);
    FeatureTrack kept = ex.track;
    kept.num_frames = action.num_frames;
    kept.values = action.example;
    kept.free = action.free;

    // tau_k per effector set: the example replayed at other tempos gives the positive level;
    // the negatives, scored as the recognizer would score them, cap it from above but never
    // below that level
    std::vector<Subspace> subspaces(kNumMasks);
    for (int mask = 1; mask < kNumMasks; ++mask) {
      subspaces[mask] =
          BuildSubspace(action, static_cast<EffectorMask>(mask), options.variance_share);
    }
    const int hold_frames = HoldFrames(options, features);
    std::array<double, kNumMasks> negative_level;
    negative_level.fill(kInf);
    for (const FeatureTrack& neg : negatives) {
      NegativeLevels(subspaces, neg, options.alpha, hold_frames, negative_level);
    }
    for (int mask = 1; mask < kNumMasks; ++mask) {
      const Subspace& s = subspaces[mask];
      std::vector<double> positive;
      for (double tempo : kCalibrationTempos) {
        const std::vector<double> e = SmoothedErrors(s, Retimed(kept, tempo), options.alpha);
        positive.insert(positive.end(), e.begin(), e.end());
      }
      const double level = Percentile(positive, kCalibrationPercentile);
      const int num_free = std::popcount(static_cast<unsigned>(mask));
      const double floor = options.tolerance * options.tolerance * num_free;
      double tau = std::max(options.threshold_margin * level, floor);
      const double negative_cap = options.negative_share * negative_level[mask];
      if (negative_cap < tau) tau = std::max(level, negative_cap);
      // never so loose that the rest pose itself would pass: at most rest_share of the smallest
      // squared distance (over D) from a kept example frame to the rest pose
      double rest_distance = kInf;
      for (int f = 0; f < action.num_frames; ++f) {
        const double* w = action.example.data() + static_cast<std::size_t>(f) * kFeatureSize;
        double d0 = 0, d1 = 0;
        for (int i : s.idx) {
          d0 += (w[i] - rest0[i]) * (w[i] - rest0[i]);
          d1 += (w[i] - rest1[i]) * (w[i] - rest1[i]);
        }
        rest_distance = std::min({rest_distance, d0, d1});
      }
      tau = std::min(tau, options.rest_share * rest_distance);
      action.threshold[mask] = std::max(tau, 1e-9);
    }
    model.actions.push_back(std::move(action));
  }
  return model;
}

struct Recognizer::Impl {
  double alpha = 0.3;
  std::vector<std::string> names;
  std::vector<int> num_frames;
  std::vector<std::vector<int>> frames;  // per action: example frame index of each kept frame
  std::vector<int> source_frames;        // per action: frames of the whole example
  // (num_actions x kNumMasks) subspaces; mask 0 unused
  std::vector<Subspace> subspaces;
  std::vector<double> smoothed;  // E_t per action
  std::vector<double> ratios;    // E_t / tau per action
  bool started = false;
  internal::Hold hold;
  Eigen::VectorXd centred = Eigen::VectorXd(kFeatureSize);
  Eigen::VectorXd u = Eigen::VectorXd(kFeatureSize);

  const Subspace& At(int action, int mask) const { return subspaces[action * kNumMasks + mask]; }
};

Recognizer::Recognizer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Recognizer::Recognizer(Recognizer&&) noexcept = default;
Recognizer& Recognizer::operator=(Recognizer&&) noexcept = default;
Recognizer::~Recognizer() = default;

int FindAction(const RecognizerModel& model, std::string_view name) {
  for (std::size_t k = 0; k < model.actions.size(); ++k) {
    if (model.actions[k].name == name) return static_cast<int>(k);
  }
  return -1;
}

std::string ActionNames(const RecognizerModel& model) {
  std::string names;
  for (const ActionModel& a : model.actions) names += (names.empty() ? "" : ", ") + a.name;
  return names.empty() ? "none" : names;
}

Result<Recognizer> Recognizer::Create(const RecognizerModel& model) {
  const std::string what = "cannot create recognizer";
  if (!model.options.Validate()) return Error{what, "options", "recognizer options out of range"};
  auto impl = std::make_unique<Impl>();
  impl->alpha = model.options.alpha;
  impl->hold.frames = HoldFrames(model.options, model.features);
  for (std::size_t k = 0; k < model.actions.size(); ++k) {
    const ActionModel& a = model.actions[k];
    const std::string where = "actions[" + std::to_string(k) + "] (" + a.name + ")";
    if (a.num_frames < 3 ||
        a.example.size() != static_cast<std::size_t>(a.num_frames) * kFeatureSize) {
      return Error{
          what, where,
          "the example must hold num_frames (>= 3) x " + std::to_string(kFeatureSize) + " numbers"};
    }
    for (double v : a.example) {
      if (!std::isfinite(v)) return Error{what, where, "the example holds a non-finite number"};
    }
    impl->names.push_back(a.name);
    if (a.frames.size() != static_cast<std::size_t>(a.num_frames) ||
        std::any_of(a.frames.begin(), a.frames.end(),
                    [&](int f) { return f < 0 || f >= a.source_frames; })) {
      return Error{what, where, "frames must hold num_frames indices in [0, source_frames)"};
    }
    impl->num_frames.push_back(a.num_frames);
    impl->frames.push_back(a.frames);
    impl->source_frames.push_back(a.source_frames);
    impl->subspaces.emplace_back();  // mask 0: no effector, never used
    for (int mask = 1; mask < kNumMasks; ++mask) {
      if (!(a.threshold[mask] > 0) || !std::isfinite(a.threshold[mask])) {
        return Error{
            what, where,
            "threshold for effector set " + std::to_string(mask) + " must be a positive number"};
      }
      impl->subspaces.push_back(
          BuildSubspace(a, static_cast<EffectorMask>(mask), model.options.variance_share));
    }
  }
  impl->smoothed.assign(model.actions.size(), 0.0);
  impl->ratios.assign(model.actions.size(), kInf);
  return Recognizer(std::move(impl));
}

Recognition Recognizer::Step(std::span<const double> w, EffectorMask free) {
  TANDEM_ASSERT(w.size() == static_cast<std::size_t>(kFeatureSize), "w has kFeatureSize values");
  Impl& s = *impl_;
  Recognition out;
  free &= kAllEffectors;
  if (free == 0) {
    // every effector constrained: nothing to compare, and E_t keeps its last value
    std::fill(s.ratios.begin(), s.ratios.end(), kInf);
    return s.hold.Apply(out);
  }
  double best_ratio = 1.0;  // E_t / tau_k: under 1 is recognized, the smallest wins
  for (int k = 0; k < num_actions(); ++k) {
    const Subspace& sub = s.At(k, free);
    int frame = 0;
    const double e = FrameError(sub, w, s.centred, s.u, &frame);
    s.smoothed[k] = s.started ? s.alpha * e + (1 - s.alpha) * s.smoothed[k] : e;  // Eq. 4
    s.ratios[k] = s.smoothed[k] / sub.threshold;
    if (s.ratios[k] < best_ratio) {
      best_ratio = s.ratios[k];
      out.action = k;
      out.confidence = 1.0 - s.ratios[k];
      out.example_frame = frame;
      out.example_frame = s.frames[k][frame];
      out.phase = static_cast<double>(out.example_frame) / std::max(1, s.source_frames[k] - 1);
    }
  }
  s.started = true;
  return s.hold.Apply(out);
}

void Recognizer::Reset() {
  std::fill(impl_->smoothed.begin(), impl_->smoothed.end(), 0.0);
  std::fill(impl_->ratios.begin(), impl_->ratios.end(), kInf);
  impl_->started = false;
  impl_->hold.Reset();
}

int Recognizer::num_actions() const { return static_cast<int>(impl_->names.size()); }

std::span<const double> Recognizer::score_ratios() const { return impl_->ratios; }

int Recognizer::num_components(int action, EffectorMask free) const {
  TANDEM_ASSERT(action >= 0 && action < num_actions() && free > 0 && free < kNumMasks,
                "action and effector set in range");
  return static_cast<int>(impl_->At(action, free).basis.cols());
}

}  // namespace tandem::recognition
