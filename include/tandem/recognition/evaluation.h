// Scoring a recognizer on labelled segments: detection rate, false positives per minute,
// detection latency, confusion matrix (the figures of issue 5's acceptance).
#pragma once

#include <span>
#include <vector>

#include "tandem/recognition/recognizer.h"

namespace tandem::recognition {

// The recognizer's output on one labelled segment, run from a reset state.
struct SegmentOutcome {
  int truth = -1;                   // action index, -1 for a segment with no action ("none")
  double frame_rate = 30.0;         // [Hz] of `frames`
  std::vector<Recognition> frames;  // one per segment frame
};

struct Evaluation {
  int action_segments = 0;    // segments whose truth is an action
  int detected = 0;           // of those, how many the recognizer named correctly at some frame
  double detection_rate = 0;  // detected / action_segments (0 if none)
  double none_minutes = 0;    // [min] total length of the "none" segments
  int false_positives = 0;    // onsets of any action inside "none" segments
  double false_positives_per_min = 0;
  // per detected segment: (first frame with the right action) / (segment frames - 1)
  std::vector<double> latency_fractions;
  double median_latency_fraction = 0;  // 0 if nothing was detected
  // (num_actions + 1) x (num_actions + 1), rows = truth, columns = the first action the
  // recognizer named in the segment; the last row and column are "none"
  std::vector<std::vector<int>> confusion;
};

// Scores segments. An onset is a frame whose action differs from the previous frame's and is
// not "none". An action segment counts as detected if its true action is named at any frame;
// its confusion column is the first action named (or none).
Evaluation Evaluate(std::span<const SegmentOutcome> segments, int num_actions);

}  // namespace tandem::recognition
