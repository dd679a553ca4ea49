#include "tandem/control/support.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

namespace tandem::control {
namespace {

using anim::Segment;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int I(Segment s) { return static_cast<int>(s); }

// The 16-body tree of anim::BodyModel, bodies in Segment order: pelvis root; abdomen, thorax,
// head up the spine; arms from the thorax; legs from the pelvis.
std::array<int, anim::kNumSegments> HumanParents() {
  std::array<int, anim::kNumSegments> p{};
  p[I(Segment::kPelvis)] = -1;
  p[I(Segment::kAbdomen)] = I(Segment::kPelvis);
  p[I(Segment::kThorax)] = I(Segment::kAbdomen);
  p[I(Segment::kHead)] = I(Segment::kThorax);
  p[I(Segment::kUpperArmLeft)] = I(Segment::kThorax);
  p[I(Segment::kForearmLeft)] = I(Segment::kUpperArmLeft);
  p[I(Segment::kHandLeft)] = I(Segment::kForearmLeft);
  p[I(Segment::kUpperArmRight)] = I(Segment::kThorax);
  p[I(Segment::kForearmRight)] = I(Segment::kUpperArmRight);
  p[I(Segment::kHandRight)] = I(Segment::kForearmRight);
  p[I(Segment::kThighLeft)] = I(Segment::kPelvis);
  p[I(Segment::kShankLeft)] = I(Segment::kThighLeft);
  p[I(Segment::kFootLeft)] = I(Segment::kShankLeft);
  p[I(Segment::kThighRight)] = I(Segment::kPelvis);
  p[I(Segment::kShankRight)] = I(Segment::kThighRight);
  p[I(Segment::kFootRight)] = I(Segment::kShankRight);
  return p;
}

using Flags = std::array<bool, anim::kNumSegments>;
using Weights = std::array<double, anim::kNumSegments>;

Flags Contacts(std::initializer_list<Segment> touching) {
  Flags f{};
  for (Segment s : touching) f[I(s)] = true;
  return f;
}

Weights Weigh(const Flags& contacts, const SupportRuleParams& params = {},
              std::span<const double> overrides = {}) {
  const auto parents = HumanParents();
  Weights y{};
  SupportWeights(parents, contacts, params, overrides, y);
  return y;
}

TEST(SupportRule, PaperExampleStandingPelvisFeelsOneEighth) {
  const Weights y = Weigh(Contacts({Segment::kFootLeft, Segment::kFootRight}));
  EXPECT_EQ(y[I(Segment::kFootLeft)], 1.0);
  EXPECT_EQ(y[I(Segment::kFootRight)], 1.0);
  EXPECT_EQ(y[I(Segment::kShankLeft)], 0.5);
  EXPECT_EQ(y[I(Segment::kThighRight)], 0.25);
  EXPECT_EQ(y[I(Segment::kPelvis)], 0.125);  // "the third body up from the feet feels 1/8"
  EXPECT_EQ(y[I(Segment::kAbdomen)], 1.0 / 16);
  EXPECT_EQ(y[I(Segment::kThorax)], 1.0 / 32);
  EXPECT_EQ(y[I(Segment::kHead)], 1.0 / 64);
  EXPECT_EQ(y[I(Segment::kUpperArmLeft)], 1.0 / 64);
  EXPECT_EQ(y[I(Segment::kHandRight)], 1.0 / 256);
}

TEST(SupportRule, OneFootTheOtherLegIsFarAway) {
  const auto parents = HumanParents();
  const auto k = SupportDistances(parents, Contacts({Segment::kFootLeft}));
  EXPECT_EQ(k[I(Segment::kPelvis)], 3);
  EXPECT_EQ(k[I(Segment::kThighRight)], 4);
  EXPECT_EQ(k[I(Segment::kFootRight)], 6);
  const Weights y = Weigh(Contacts({Segment::kFootLeft}));
  EXPECT_EQ(y[I(Segment::kFootRight)], 1.0 / 64);
}

TEST(SupportRule, HandOnTheGround) {
  // a hand down, feet up (a cartwheel): distances run from the hand through the thorax
  const auto parents = HumanParents();
  const auto k = SupportDistances(parents, Contacts({Segment::kHandLeft}));
  EXPECT_EQ(k[I(Segment::kForearmLeft)], 1);
  EXPECT_EQ(k[I(Segment::kThorax)], 3);
  EXPECT_EQ(k[I(Segment::kHead)], 4);
  EXPECT_EQ(k[I(Segment::kHandRight)], 6);
  EXPECT_EQ(k[I(Segment::kPelvis)], 5);
  EXPECT_EQ(k[I(Segment::kFootRight)], 8);
  // hand and a foot: each body takes the nearer support
  const auto both = SupportDistances(parents, Contacts({Segment::kHandLeft, Segment::kFootRight}));
  EXPECT_EQ(both[I(Segment::kAbdomen)], 4);    // 4 from either
  EXPECT_EQ(both[I(Segment::kThorax)], 3);     // hand side
  EXPECT_EQ(both[I(Segment::kPelvis)], 3);     // foot side
  EXPECT_EQ(both[I(Segment::kThighLeft)], 4);  // foot side, through the pelvis
}

TEST(SupportRule, AirbornePureDynamicIsZeroEverywhere) {
  const auto parents = HumanParents();
  const auto k = SupportDistances(parents, Flags{});
  for (int b : k) EXPECT_EQ(b, -1);
  const Weights y = Weigh(Flags{});
  for (double w : y) EXPECT_EQ(w, 0.0);
}

TEST(SupportRule, AirborneFromRootIsAVirtualSupportUnderThePelvis) {
  const Weights y = Weigh(Flags{}, {.alpha = 0.5, .airborne = AirborneRule::kFromRoot});
  EXPECT_EQ(y[I(Segment::kPelvis)], 0.5);
  EXPECT_EQ(y[I(Segment::kThighLeft)], 0.25);
  EXPECT_EQ(y[I(Segment::kFootRight)], 1.0 / 16);
  EXPECT_EQ(y[I(Segment::kThorax)], 0.125);
  EXPECT_EQ(y[I(Segment::kHandLeft)], 1.0 / 64);
  // only when airborne
  const Weights standing = Weigh(Contacts({Segment::kFootLeft, Segment::kFootRight}),
                                 {.alpha = 0.5, .airborne = AirborneRule::kFromRoot});
  EXPECT_EQ(standing[I(Segment::kPelvis)], 0.125);
}

TEST(SupportRule, AlphaExtremes) {
  const Flags feet = Contacts({Segment::kFootLeft, Segment::kFootRight});
  const Weights zero = Weigh(feet, {.alpha = 0.0});
  EXPECT_EQ(zero[I(Segment::kFootLeft)], 1.0);
  EXPECT_EQ(zero[I(Segment::kShankLeft)], 0.0);
  const Weights one = Weigh(feet, {.alpha = 1.0});
  for (double w : one) EXPECT_EQ(w, 1.0);
  const Weights clamped = Weigh(feet, {.alpha = 7.0});
  EXPECT_EQ(clamped[I(Segment::kHead)], 1.0);
}

TEST(SupportRule, OverridesReplaceTheRule) {
  Weights overrides;
  overrides.fill(kNaN);
  overrides[I(Segment::kThorax)] = 0.0;    // the chest is pure physics (to be hit by a ball)
  overrides[I(Segment::kHandLeft)] = 1.0;  // a hand held kinematically
  overrides[I(Segment::kHead)] = 2.0;      // clamped
  const Weights y = Weigh(Contacts({Segment::kFootLeft, Segment::kFootRight}), {}, overrides);
  EXPECT_EQ(y[I(Segment::kThorax)], 0.0);
  EXPECT_EQ(y[I(Segment::kHandLeft)], 1.0);
  EXPECT_EQ(y[I(Segment::kHead)], 1.0);
  EXPECT_EQ(y[I(Segment::kPelvis)], 0.125);  // the rest as before
  // overrides apply in the air too
  const Weights air = Weigh(Flags{}, {}, overrides);
  EXPECT_EQ(air[I(Segment::kHandLeft)], 1.0);
  EXPECT_EQ(air[I(Segment::kPelvis)], 0.0);
}

TEST(SupportRule, BodyParentsOfABodyModel) {
  anim::BodyModel model;
  for (int p : {-1, 0, 1, 0}) model.bodies.push_back({.parent = p});
  EXPECT_EQ(BodyParents(model), (std::vector<int>{-1, 0, 1, 0}));
}

TEST(SupportWeightFilter, FirstOrderStepResponse) {
  SupportWeightFilter filter(0.02);
  const std::array<double, 2> before{0.125, 1.0}, after{1.0, 0.0};
  auto y = filter.Update(before, 1e-3);  // first update takes the target
  EXPECT_EQ(y[0], 0.125);
  for (int i = 0; i < 20; ++i) y = filter.Update(after, 1e-3);
  // one time constant: 63.2 % of the step
  EXPECT_NEAR(y[0], 0.125 + (1.0 - 0.125) * (1 - std::exp(-1.0)), 1e-12);
  EXPECT_NEAR(y[1], std::exp(-1.0), 1e-12);
  for (int i = 0; i < 200; ++i) y = filter.Update(after, 1e-3);
  EXPECT_NEAR(y[0], 1.0, 1e-4);
  filter.Reset();
  EXPECT_EQ(filter.Update(before, 1e-3)[1], 1.0);
}

TEST(SupportWeightFilter, ZeroTimeConstantPassesThrough) {
  SupportWeightFilter filter(0.0);
  const std::array<double, 1> a{0.5}, b{0.25};
  filter.Update(a, 1e-3);
  EXPECT_EQ(filter.Update(b, 1e-3)[0], 0.25);
}

}  // namespace
}  // namespace tandem::control
