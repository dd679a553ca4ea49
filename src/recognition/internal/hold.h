// The hold rule both recognizers share: a candidate action (the best one under its threshold
// this frame) is reported only once it has been the candidate for `frames` consecutive frames,
// so a passing resemblance of one or two frames is not an onset.
#pragma once

#include "tandem/recognition/recognizer.h"

namespace tandem::recognition::internal {

struct Hold {
  int frames = 1;  // >= 1
  int candidate = -1;
  int count = 0;

  // The Recognition to report for this frame's candidate `r`.
  Recognition Apply(const Recognition& r) {
    if (r.action != candidate) {
      candidate = r.action;
      count = 0;
    }
    ++count;
    if (r.action >= 0 && count < frames) return Recognition{};
    return r;
  }
  void Reset() {
    candidate = -1;
    count = 0;
  }
};

}  // namespace tandem::recognition::internal
