#include "tandem/control/hit_response.h"

#include <gtest/gtest.h>

#include <vector>

namespace tandem::control {
namespace {

// A chain 0 - 1 - 2 - 3 with a branch 1 - 4.
const std::vector<int> kParents = {-1, 0, 1, 2, 1};

TEST(HitResponseTest, TouchesBelowTheThresholdDoNothing) {
  HitResponse hits(kParents, {.min_impulse = 1.0, .full_impulse = 5.0});
  const std::vector<double> touch = {0, 0, 0.01, 0, 0};  // 10 N for 1 ms
  for (int i = 0; i < 100; ++i) hits.Update(touch, 0.001);
  for (double g : hits.gain_scale()) EXPECT_DOUBLE_EQ(g, 1.0);
}

TEST(HitResponseTest, AFullHitRelaxesTheBodyAndSpreadsByTreeDistance) {
  HitResponseParams p{.min_impulse = 1.0, .full_impulse = 5.0, .relaxed_gain = 0.1, .spread = 0.5};
  HitResponse hits(kParents, p);
  hits.Update(std::vector<double>{0, 0, 0, 6.0, 0}, 0.001);  // 6 N s on body 3 in one step
  const auto r = hits.relaxation();
  EXPECT_DOUBLE_EQ(r[3], 1.0);
  EXPECT_DOUBLE_EQ(r[2], 0.5);
  EXPECT_DOUBLE_EQ(r[1], 0.25);
  EXPECT_DOUBLE_EQ(r[0], 0.125);
  EXPECT_DOUBLE_EQ(r[4], 0.125);  // 3 - 2 - 1 - 4
  EXPECT_DOUBLE_EQ(hits.gain_scale()[3], 0.1);
  EXPECT_DOUBLE_EQ(hits.gain_scale()[2], 1.0 - 0.9 * 0.5);
}

TEST(HitResponseTest, ImpulseAccumulatesOverAnImpactAndScalesTheRelaxation) {
  HitResponse hits(kParents, {.min_impulse = 1.0, .full_impulse = 5.0, .impulse_window = 1.0});
  // 300 N for 10 ms = 3 N s, half way between min and full
  for (int i = 0; i < 10; ++i) hits.Update(std::vector<double>{0.3, 0, 0, 0, 0}, 0.001);
  EXPECT_NEAR(hits.relaxation()[0], 0.5, 0.02);
}

TEST(HitResponseTest, RecoversLinearlyOverTheRecoveryTime) {
  HitResponse hits(kParents, {.impulse_window = 0.001, .recovery_time = 0.5});
  hits.Update(std::vector<double>{10, 0, 0, 0, 0}, 0.001);
  const std::vector<double> none(5, 0.0);
  for (int i = 0; i < 250; ++i) hits.Update(none, 0.001);
  EXPECT_NEAR(hits.relaxation()[0], 0.5, 0.01);
  for (int i = 0; i < 260; ++i) hits.Update(none, 0.001);
  EXPECT_DOUBLE_EQ(hits.relaxation()[0], 0.0);
  EXPECT_DOUBLE_EQ(hits.gain_scale()[0], 1.0);
}

TEST(HitResponseTest, DisabledKeepsFullGains) {
  HitResponse hits(kParents, {.enabled = false});
  hits.Update(std::vector<double>{100, 100, 100, 100, 100}, 0.001);
  for (double g : hits.gain_scale()) EXPECT_DOUBLE_EQ(g, 1.0);
}

}  // namespace
}  // namespace tandem::control
