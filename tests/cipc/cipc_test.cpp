#include "tandem/cipc/cipc.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tandem/cipc/interaction.h"

namespace tandem::cipc {
namespace {

CipcModel TestModel() {
  const models::CartPendulumParams p{.cart_mass = 10, .pendulum_mass = 60, .length = 1.0};
  auto model = MakeCipcModel({.pendulums = {p, p}});
  EXPECT_TRUE(model.ok()) << model.error().message();
  return *model;
}

TEST(LocalFrame, ForwardPointsAtPartnerAndLateralIsLeft) {
  const LocalFrame f = MakeLocalFrame(Vec2(1, 1), Vec2(1, 3));
  EXPECT_NEAR(f.distance, 2.0, 1e-12);
  EXPECT_LT((f.forward - Vec2(0, 1)).norm(), 1e-12);
  EXPECT_LT((f.lateral - Vec2(-1, 0)).norm(), 1e-12);  // +90° about Z from +Y is −X
  const LocalFrame same = MakeLocalFrame(Vec2(1, 1), Vec2(1, 1), Vec2(0, 2));
  EXPECT_LT((same.forward - Vec2(0, 1)).norm(), 1e-12);
}

TEST(InteractionControl, FeedforwardAtTheDesiredRelationAndFeedbackSigns) {
  const InteractionGains g;
  const LocalFrame f = MakeLocalFrame(Vec2(0, 0), Vec2(2, 0));
  const InteractionParams at{.desired_distance = 2.0,
                             .desired_angular_velocity = 0.3,
                             .feedforward_forward = 0.1,
                             .feedforward_lateral = 0.3};
  // moving laterally at r θ̂̇ = 1 * 0.3 m/s: both errors are zero, only the feed-forward remains
  const DesiredMotion m = InteractionControl(g, at, f, Vec2(0, 0.3));
  EXPECT_NEAR(m.angular_velocity, 0.3, 1e-12);
  EXPECT_NEAR(m.alpha, 0.1, 1e-12);
  EXPECT_NEAR(m.beta, 0.3, 1e-12);
  EXPECT_LT((m.velocity - Vec2(0.1, 0.3)).norm(), 1e-12);
  // too far: move towards the partner; turning too slowly: move more to the left
  InteractionParams near = at;
  near.desired_distance = 1.0;
  EXPECT_GT(InteractionControl(g, near, f, Vec2(0, 0.3)).alpha, 0.1);
  EXPECT_GT(InteractionControl(g, at, f, Vec2(0, 0.0)).beta, 0.3);
}

TEST(Cipc, PairSettlesAtDesiredDistance) {
  const CipcModel model = TestModel();
  const InteractionParams params{.desired_distance = 1.2};
  CipcState s = MakeCipcState({Vec2(0, 0), Vec2(2.2, 0.3)}, {Vec2(0.3, 0), Vec2::Zero()});
  for (int i = 0; i < 1200; ++i) StepCipc(model, {params, params}, 1.0 / 120, s);
  const Vec2 c0 = s.pendulums[0].Com(model.pendulums[0]);
  const Vec2 c1 = s.pendulums[1].Com(model.pendulums[1]);
  EXPECT_NEAR((c1 - c0).norm(), 1.2, 1e-4);
  EXPECT_LT(s.pendulums[0].ComVelocity(model.pendulums[0]).norm(), 1e-3);
}

TEST(Cipc, PairTurnsAtDesiredRate) {
  const CipcModel model = TestModel();
  const double d_hat = 1.5, turn = 0.6;  // [m], [rad/s]
  // k4 = r θ̂̇ makes the lateral speed r θ̂̇ at equilibrium (β = k4 when θ̇ = θ̂̇)
  const InteractionParams params{.desired_distance = d_hat,
                                 .desired_angular_velocity = turn,
                                 .feedforward_lateral = 0.5 * d_hat * turn};
  CipcState s = MakeCipcState({Vec2(0, 0), Vec2(1.6, 0.3)}, {Vec2::Zero(), Vec2::Zero()});
  const double dt = 1.0 / 120;
  double last_angle = 0;
  double rate = 0;
  for (int i = 0; i < 1200; ++i) {  // 10 s
    StepCipc(model, {params, params}, dt, s);
    const Vec2 line =
        s.pendulums[1].Com(model.pendulums[1]) - s.pendulums[0].Com(model.pendulums[0]);
    const double angle = std::atan2(line.y(), line.x());
    if (i > 0) rate = std::remainder(angle - last_angle, 2 * kPi) / dt;
    last_angle = angle;
  }
  const Vec2 c0 = s.pendulums[0].Com(model.pendulums[0]);
  const Vec2 c1 = s.pendulums[1].Com(model.pendulums[1]);
  // circling needs a centripetal pull, which the distance feedback supplies from a small
  // stretch of the gap (no feed-forward along v_f here)
  EXPECT_NEAR((c1 - c0).norm(), d_hat, 0.1);
  EXPECT_GT((c1 - c0).norm(), d_hat);
  // both stepping to their own left: the line between them turns clockwise (−Z)
  EXPECT_NEAR(rate, -turn, 0.03);
  // both pendulums stay upright
  for (const PlanarPendulum& p : s.pendulums) {
    for (const models::CartPendulumState& a : p.axes) EXPECT_LT(std::abs(a.angle), 0.1);
  }
}

TEST(Cipc, PartnerFollowsWhenOneCharacterIsDriven) {
  // character 1 is steered backwards (feed-forward −0.5 m/s along v_f, as a user would); the
  // coupling makes character 2 follow at the same speed, keeping the gap at d̂ + 0.5 / (2 k1)
  const CipcModel model = TestModel();
  const InteractionParams driven{.desired_distance = 1.5, .feedforward_forward = -0.5};
  const InteractionParams follower{.desired_distance = 1.5};
  CipcState s = MakeCipcState({Vec2(0, 0), Vec2(1.5, 0)}, {Vec2::Zero(), Vec2::Zero()});
  for (int i = 0; i < 1200; ++i) StepCipc(model, {driven, follower}, 1.0 / 120, s);
  const Vec2 v0 = s.pendulums[0].ComVelocity(model.pendulums[0]);
  const Vec2 v1 = s.pendulums[1].ComVelocity(model.pendulums[1]);
  const Vec2 c0 = s.pendulums[0].Com(model.pendulums[0]);
  const Vec2 c1 = s.pendulums[1].Com(model.pendulums[1]);
  EXPECT_LT((v0 - Vec2(-0.25, 0)).norm(), 1e-3);
  EXPECT_LT((v1 - v0).norm(), 1e-3);
  EXPECT_NEAR((c1 - c0).norm(), 1.5 + 0.5 / (2 * model.gains.distance), 1e-3);
}

TEST(Cipc, RefusesNonPositiveGains) {
  auto model = MakeCipcModel({.gains = {.distance = 0}});
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(model.error().where, "gains.distance");
  auto bad = MakeCipcModel({.pendulums = {models::CartPendulumParams{.length = -1}, {}}});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().where, "pendulum 1: length");
}

}  // namespace
}  // namespace tandem::cipc
