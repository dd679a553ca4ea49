#include "tandem/recognition/evaluation.h"

#include <algorithm>

#include "tandem/core/assert.h"

namespace tandem::recognition {

Evaluation Evaluate(std::span<const SegmentOutcome> segments, int num_actions) {
  Evaluation ev;
  const int none = num_actions;
  ev.confusion.assign(num_actions + 1, std::vector<int>(num_actions + 1, 0));
  for (const SegmentOutcome& s : segments) {
    TANDEM_ASSERT(s.truth >= -1 && s.truth < num_actions, "segment truth in range");
    const int n = static_cast<int>(s.frames.size());
    int first_named = none;
    int first_right = -1;
    int onsets = 0;
    int previous = -1;
    for (int f = 0; f < n; ++f) {
      const int a = s.frames[f].action;
      if (a >= 0 && a != previous) ++onsets;
      if (a >= 0 && first_named == none) first_named = a;
      if (a >= 0 && a == s.truth && first_right < 0) first_right = f;
      previous = a;
    }
    ev.confusion[s.truth < 0 ? none : s.truth][first_named] += 1;
    if (s.truth < 0) {
      ev.none_minutes += (n > 0 ? n / s.frame_rate : 0.0) / 60.0;
      ev.false_positives += onsets;
      continue;
    }
    ++ev.action_segments;
    if (first_right >= 0) {
      ++ev.detected;
      ev.latency_fractions.push_back(n > 1 ? static_cast<double>(first_right) / (n - 1) : 0.0);
    }
  }
  if (ev.action_segments > 0) {
    ev.detection_rate = static_cast<double>(ev.detected) / ev.action_segments;
  }
  if (ev.none_minutes > 0) ev.false_positives_per_min = ev.false_positives / ev.none_minutes;
  if (!ev.latency_fractions.empty()) {
    std::vector<double> sorted = ev.latency_fractions;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t k = sorted.size();
    ev.median_latency_fraction = k % 2 ? sorted[k / 2] : 0.5 * (sorted[k / 2 - 1] + sorted[k / 2]);
  }
  return ev;
}

}  // namespace tandem::recognition
