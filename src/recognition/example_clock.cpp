#include "tandem/recognition/example_clock.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tandem/core/assert.h"

namespace tandem::recognition {

bool ExampleClockOptions::Validate() const {
  return gain > 0 && gain <= 1 && rate_gain >= 0 && rate_gain < 1 && min_rate > 0 &&
         max_rate >= min_rate && gate > 0 && relock_frames >= 1 && max_backward >= 0 &&
         coast >= 0 && fallback_rate >= 0 && window > 0 && min_votes >= 1;
}

ExampleClock::ExampleClock(const ActionModel& model, int action, const ExampleClockOptions& options,
                           double start_time)
    : options_(options),
      action_(action),
      first_(model.start_time),
      last_(model.ExampleTime(std::max(0, model.source_frames - 1))),
      frame_rate_(model.frame_rate),
      start_time_(start_time) {
  TANDEM_ASSERT(options.Validate(), "invalid ExampleClockOptions");
  TANDEM_ASSERT(model.frame_rate > 0, "the action's frame rate is positive");
  Reset();
}

void ExampleClock::Reset() {
  started_ = false;
  t_ = 0;
  time_ = start_time_;
  rate_ = 1;
  following_ = false;
  locked_ = false;
  window_.clear();
  peak_ = start_time_;
  outliers_ = 0;
  since_followed_ = options_.coast;  // nothing to coast on
}

double ExampleClock::Lock(double matched) {
  time_ = std::clamp(matched, first_, last_);
  rate_ = 1;
  locked_ = true;
  peak_ = time_;
  outliers_ = 0;
  return time_;
}

double ExampleClock::Unfollowed(double dt) const {
  // coast at the last tempo through a short dropout, then the fallback tempo
  const double coasting = locked_ ? std::clamp(options_.coast - since_followed_, 0.0, dt) : 0.0;
  return time_ + rate_ * coasting + options_.fallback_rate * (dt - coasting);
}

double ExampleClock::Update(const Recognition& r, double t) {
  const double dt = started_ ? std::max(0.0, t - t_) : 0.0;
  started_ = true;
  t_ = t;
  // the window of recent matches (older ones out, even while not recognized)
  std::erase_if(window_, [&](const auto& m) { return m.first < t - options_.window; });
  const auto fallback = [&] {
    time_ = Unfollowed(dt);
    since_followed_ += dt;
    if (since_followed_ >= options_.coast) locked_ = false;
    following_ = false;
    return time_;
  };
  if (r.action != action_) return fallback();
  window_.emplace_back(t, first_ + r.example_frame / frame_rate_);
  if (!locked_ && static_cast<int>(window_.size()) < options_.min_votes) return fallback();
  // the estimate: the median of the window's matches carried forward to now
  scratch_.clear();
  for (const auto& [at, matched] : window_) scratch_.push_back(matched + rate_ * (t - at));
  const auto middle = scratch_.begin() + static_cast<std::ptrdiff_t>(scratch_.size() / 2);
  std::nth_element(scratch_.begin(), middle, scratch_.end());
  const double estimate = *middle;
  following_ = true;
  since_followed_ = 0;
  if (!locked_) return Lock(estimate);
  const double predicted = time_ + rate_ * dt;
  const double error = estimate - predicted;
  if (std::abs(error) > options_.gate) {
    // far from where the clock is: another part of the example that looks alike, unless it
    // persists
    if (++outliers_ >= options_.relock_frames) return Lock(estimate);
    time_ = predicted;
  } else {
    outliers_ = 0;
    time_ = predicted + options_.gain * error;
    // the tempo follows the error that persists (dt = 0: two recognitions at one instant)
    if (dt > 0) {
      rate_ =
          std::clamp(rate_ + options_.rate_gain * error / dt, options_.min_rate, options_.max_rate);
    }
  }
  // never far backwards, never outside the action
  time_ = std::clamp(std::max(time_, peak_ - options_.max_backward), first_, last_);
  peak_ = std::max(peak_, time_);
  return time_;
}

std::optional<double> ExampleClock::Predicted(double t) const {
  if (!locked_) return std::nullopt;
  return std::clamp(TimeAt(t), first_, last_);
}

double ExampleClock::TimeAt(double t) const {
  const double dt = std::max(0.0, t - t_);
  if (following_) return std::min(time_ + rate_ * dt, last_);
  return Unfollowed(dt);
}

Result<PhaseFollower> PhaseFollower::Create(const PhaseFollowerSpec& spec,
                                            const anim::Skeleton& skeleton,
                                            const anim::Pose& reference, std::string_view source) {
  const std::string what = "cannot follow the example with the recognizer";
  const int action = FindAction(spec.model, spec.action);
  if (action < 0) {
    return Error{
        what, std::string(source),
        "no action '" + spec.action + "' in the model (it has: " + ActionNames(spec.model) + ")"};
  }
  if (!(spec.velocity_weight >= 0)) {
    return Error{what, std::string(source), "velocity_weight must be >= 0"};
  }
  if (!(spec.lookalike_share >= 1)) {
    return Error{what, std::string(source), "lookalike_share must be >= 1"};
  }
  if (!spec.clock.Validate()) return Error{what, std::string(source), "clock options out of range"};
  if (!spec.model.features.Validate()) {
    return Error{what, std::string(source), "the model's feature options are out of range"};
  }
  auto recognizer = Recognizer::Create(spec.model);
  if (!recognizer) {
    return Error{what, std::string(source),
                 recognizer.error().where + ": " + recognizer.error().why};
  }
  auto stream = FeatureStream::Create(skeleton, reference, spec.model.features, spec.floor, source);
  if (!stream) return stream.error();
  ExampleClock clock(spec.model.actions[action], action, spec.clock, spec.clock_origin);
  return PhaseFollower(std::move(*stream), std::move(*recognizer), spec.model.actions[action],
                       spec.velocity_weight, spec.lookalike_share, clock, spec.clock_origin);
}

int PhaseFollower::Match(const FeatureFrame& frame) {
  // the recognizer's comparison (positions and scaled velocities over the free effectors), the
  // velocities weighted more
  const EffectorMask free = (frame.free & kAllEffectors) ? frame.free : kAllEffectors;
  const double k2 = velocity_weight_ * velocity_weight_;
  if (action_.num_frames == 0) return 0;  // nothing learnt (a model refuses this; be safe)
  distances_.assign(static_cast<std::size_t>(action_.num_frames), 0.0);
  int nearest = 0;
  for (int i = 0; i < action_.num_frames; ++i) {
    const double* x = action_.example.data() + static_cast<std::size_t>(i) * kFeatureSize;
    double d = 0;
    for (int e = 0; e < kNumEffectors; ++e) {
      if (!(free & (1u << e))) continue;
      for (int c = 0; c < kValuesPerEffector; ++c) {
        const int j = e * kValuesPerEffector + c;
        const double diff = frame.w[j] - x[j];
        d += (c < 3 ? 1.0 : k2) * diff * diff;
      }
    }
    distances_[i] = d;
    if (d < distances_[nearest]) nearest = i;
  }
  const double lookalike = lookalike_share_ * distances_[nearest];
  const auto time_of = [&](int i) { return action_.ExampleTime(action_.frames[i]); };
  int chosen = nearest;
  if (const std::optional<double> predicted = clock_.Predicted(frame.time)) {
    // the same part of the example as the clock, unless it is much worse than elsewhere
    int near = -1;
    for (int i = 0; i < action_.num_frames; ++i) {
      if (std::abs(time_of(i) - *predicted) > clock_.options().gate) continue;
      if (near < 0 || distances_[i] < distances_[near]) near = i;
    }
    if (near >= 0 && distances_[near] <= lookalike) chosen = near;
  } else {
    // not locked on: the first cycle that looks alike (a local minimum along the example)
    for (int i = 0; i < nearest; ++i) {
      const bool minimum =
          (i == 0 || distances_[i] <= distances_[i - 1]) && distances_[i] <= distances_[i + 1];
      if (minimum && distances_[i] <= lookalike) {
        chosen = i;
        break;
      }
    }
  }
  return action_.frames[chosen];
}

double PhaseFollower::Push(const anim::Pose& pose, double t) {
  for (const FeatureFrame& f : stream_.Push(pose, t)) {
    last_ = recognizer_.Step(f.w, f.free);
    Recognition r = last_;
    if (r.action == clock_.action() && velocity_weight_ > 0) r.example_frame = Match(f);
    clock_.Update(r, f.time);
  }
  return clock_.TimeAt(t) - origin_;
}

void PhaseFollower::Reset() {
  stream_.Reset();
  recognizer_.Reset();
  clock_.Reset();
  last_ = Recognition{};
}

}  // namespace tandem::recognition
