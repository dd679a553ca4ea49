#include "tandem/recognition/evaluation.h"

#include <gtest/gtest.h>

namespace tandem::recognition {
namespace {

SegmentOutcome Segment(int truth, std::vector<int> actions) {
  SegmentOutcome s;
  s.truth = truth;
  s.frame_rate = 30.0;
  for (int a : actions) s.frames.push_back(Recognition{.action = a});
  return s;
}

TEST(EvaluationTest, CountsDetectionsLatencyFalsePositivesAndConfusion) {
  std::vector<int> none_frames(1800, -1);  // one minute
  none_frames[100] = 1;                    // one onset
  none_frames[101] = 1;
  none_frames[500] = 0;  // another onset
  const std::vector<SegmentOutcome> segments = {
      Segment(0, {-1, -1, 0, 0, 0}),     // detected at frame 2 of 5: latency 0.5
      Segment(1, {-1, 0, 0, 1, 1}),      // confused first with 0, then right at 3 of 5: 0.75
      Segment(1, {-1, -1, -1, -1, -1}),  // missed
      Segment(-1, none_frames),
  };
  const Evaluation ev = Evaluate(segments, 2);
  EXPECT_EQ(ev.action_segments, 3);
  EXPECT_EQ(ev.detected, 2);
  EXPECT_NEAR(ev.detection_rate, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(ev.none_minutes, 1.0, 1e-12);
  EXPECT_EQ(ev.false_positives, 2);
  EXPECT_NEAR(ev.false_positives_per_min, 2.0, 1e-12);
  ASSERT_EQ(ev.latency_fractions.size(), 2u);
  EXPECT_NEAR(ev.median_latency_fraction, 0.625, 1e-12);
  const std::vector<std::vector<int>> confusion = {{1, 0, 0}, {1, 0, 1}, {0, 1, 0}};
  EXPECT_EQ(ev.confusion, confusion);
}

TEST(EvaluationTest, EmptyInputIsAllZero) {
  const Evaluation ev = Evaluate({}, 3);
  EXPECT_EQ(ev.detection_rate, 0.0);
  EXPECT_EQ(ev.false_positives_per_min, 0.0);
  EXPECT_EQ(ev.median_latency_fraction, 0.0);
  EXPECT_EQ(ev.confusion.size(), 4u);
}

}  // namespace
}  // namespace tandem::recognition
