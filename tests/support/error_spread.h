// The figures the phase-following tests report of a set of errors: median, 90th percentile
// (the element at 0.9 (n - 1) of the sorted errors) and maximum.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace tandem::testing {

struct ErrorSpread {
  double median = 0;
  double p90 = 0;
  double max = 0;
};

// All zero for no errors.
inline ErrorSpread SpreadOf(std::vector<double> errors) {
  if (errors.empty()) return {};
  std::sort(errors.begin(), errors.end());
  return {errors[errors.size() / 2], errors[static_cast<std::size_t>(0.9 * (errors.size() - 1))],
          errors.back()};
}

}  // namespace tandem::testing
