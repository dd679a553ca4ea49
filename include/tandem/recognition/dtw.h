// Dynamic time warping nearest-neighbour baseline for the PCA recognizer.
//
// Same features and effector sets, same trained model (its learnt example frames and
// thresholds), so the two differ only in how a performance is compared with an example. Online
// subsequence DTW (open beginning, as in Sakurai et al., "Stream monitoring under the time
// warping distance", ICDE 2007): per action, a column of cumulative costs over the example's
// frames is advanced once per performance frame,
//   C(t, i) = c(t, i) + min(C(t-1, i), C(t-1, i-1), C(t, i-1)),  C(t, 0) = c(t, 0),
// with c the squared feature distance over the performer's free effectors D_t. The score of
// action k is the mean step cost C / L of the best warping path ending at t at an example frame
// past min_prefix of the example (so it can fire before the action ends); it is recognized when
// that is below tau_k(D_t), and the lowest score / tau_k wins (nearest neighbour).
#pragma once

#include <memory>
#include <span>

#include "tandem/core/error.h"
#include "tandem/recognition/recognizer.h"

namespace tandem::recognition {

class DtwRecognizer {
 public:
  // min_prefix in (0, 1]: share of the example a path must have covered to count.
  static Result<DtwRecognizer> Create(const RecognizerModel& model, double min_prefix = 0.25);

  DtwRecognizer(DtwRecognizer&&) noexcept;
  DtwRecognizer& operator=(DtwRecognizer&&) noexcept;
  ~DtwRecognizer();

  Recognition Step(std::span<const double> w, EffectorMask free);
  void Reset();

 private:
  struct Impl;
  explicit DtwRecognizer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace tandem::recognition
