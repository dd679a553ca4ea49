#include "tandem/recognition/dtw.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "internal/hold.h"
#include "tandem/core/assert.h"

namespace tandem::recognition {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

struct DtwRecognizer::Impl {
  struct Action {
    int num_frames = 0;
    int min_frame = 0;            // paths must end at or past this example frame
    std::vector<double> example;  // (n x kFeatureSize)
    std::vector<int> frames;      // (n) frame index in the example clip
    int source_frames = 0;
    std::array<double, kNumMasks> threshold{};
    std::vector<double> cost, length;  // C(t-1, i), L(t-1, i)
    std::vector<double> next_cost, next_length;
  };
  std::vector<Action> actions;
  bool started = false;
  internal::Hold hold;
};

DtwRecognizer::DtwRecognizer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DtwRecognizer::DtwRecognizer(DtwRecognizer&&) noexcept = default;
DtwRecognizer& DtwRecognizer::operator=(DtwRecognizer&&) noexcept = default;
DtwRecognizer::~DtwRecognizer() = default;

Result<DtwRecognizer> DtwRecognizer::Create(const RecognizerModel& model, double min_prefix) {
  TANDEM_ASSERT(min_prefix > 0 && min_prefix <= 1, "min_prefix in (0, 1]");
  // the same checks as the PCA recognizer's, so both accept the same models
  if (auto pca = Recognizer::Create(model); !pca) return pca.error();
  auto impl = std::make_unique<Impl>();
  impl->hold.frames =
      std::max(1, static_cast<int>(std::lround(model.options.hold * model.features.frame_rate)));
  for (const ActionModel& a : model.actions) {
    Impl::Action action;
    action.num_frames = a.num_frames;
    action.min_frame =
        std::clamp(static_cast<int>(std::ceil(min_prefix * a.num_frames)) - 1, 0, a.num_frames - 1);
    action.example = a.example;
    action.frames = a.frames;
    action.source_frames = a.source_frames;
    action.threshold = a.threshold;
    action.cost.assign(a.num_frames, kInf);
    action.length.assign(a.num_frames, 0);
    action.next_cost.assign(a.num_frames, kInf);
    action.next_length.assign(a.num_frames, 0);
    impl->actions.push_back(std::move(action));
  }
  return DtwRecognizer(std::move(impl));
}

Recognition DtwRecognizer::Step(std::span<const double> w, EffectorMask free) {
  TANDEM_ASSERT(w.size() == static_cast<std::size_t>(kFeatureSize), "w has kFeatureSize values");
  Recognition out;
  free &= kAllEffectors;
  if (free == 0) return impl_->hold.Apply(out);
  int idx[kFeatureSize];
  int d = 0;
  for (int e = 0; e < kNumEffectors; ++e) {
    if (!(free & (1u << e))) continue;
    for (int i = 0; i < kValuesPerEffector; ++i) idx[d++] = e * kValuesPerEffector + i;
  }
  double best_ratio = 1.0;  // score / tau_k: under 1 is recognized, the smallest wins
  for (std::size_t k = 0; k < impl_->actions.size(); ++k) {
    Impl::Action& a = impl_->actions[k];
    double best = kInf;
    int best_frame = 0;
    for (int i = 0; i < a.num_frames; ++i) {
      const double* x = a.example.data() + static_cast<std::size_t>(i) * kFeatureSize;
      double c = 0;
      for (int j = 0; j < d; ++j) c += (w[idx[j]] - x[idx[j]]) * (w[idx[j]] - x[idx[j]]);
      // predecessors: (t-1, i), (t-1, i-1), (t, i-1); a path may start at i = 0 at any t
      double prev = i == 0 ? 0.0 : kInf;
      double prev_length = 0;
      if (impl_->started && a.cost[i] < prev) {
        prev = a.cost[i];
        prev_length = a.length[i];
      }
      if (i > 0 && impl_->started && a.cost[i - 1] < prev) {
        prev = a.cost[i - 1];
        prev_length = a.length[i - 1];
      }
      if (i > 0 && a.next_cost[i - 1] < prev) {
        prev = a.next_cost[i - 1];
        prev_length = a.next_length[i - 1];
      }
      a.next_cost[i] = prev + c;
      a.next_length[i] = prev_length + 1;
      if (i >= a.min_frame) {
        const double mean = a.next_cost[i] / a.next_length[i];
        if (mean < best) {
          best = mean;
          best_frame = i;
        }
      }
    }
    std::swap(a.cost, a.next_cost);
    std::swap(a.length, a.next_length);
    const double ratio = best / a.threshold[free];
    if (ratio < best_ratio) {
      best_ratio = ratio;
      out.action = static_cast<int>(k);
      out.confidence = 1.0 - ratio;
      out.example_frame = a.frames[best_frame];
      out.phase = static_cast<double>(out.example_frame) / std::max(1, a.source_frames - 1);
    }
  }
  impl_->started = true;
  return impl_->hold.Apply(out);
}

void DtwRecognizer::Reset() {
  for (Impl::Action& a : impl_->actions) std::fill(a.cost.begin(), a.cost.end(), kInf);
  impl_->started = false;
  impl_->hold.Reset();
}

}  // namespace tandem::recognition
