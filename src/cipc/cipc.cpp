#include "tandem/cipc/cipc.h"

#include <fmt/format.h>

namespace tandem::cipc {

Result<CipcModel> MakeCipcModel(const CipcSpec& spec) {
  CipcModel model;
  model.pendulums = spec.pendulums;
  model.gains = spec.gains;
  model.dynamics = spec.dynamics;
  for (const auto& [name, value] : {std::pair{"gains.distance", spec.gains.distance},
                                    {"gains.angular", spec.gains.angular},
                                    {"gains.min_radius", spec.gains.min_radius},
                                    {"gains.max_speed", spec.gains.max_speed}}) {
    if (!(value > 0)) {
      return Error{.what = "cannot make the CIPC model",
                   .where = name,
                   .why = fmt::format("must be > 0, is {}", value)};
    }
  }
  for (int c = 0; c < 2; ++c) {
    auto balance = models::DesignBalanceController(spec.pendulums[c], spec.weights);
    if (!balance) {
      Error e = balance.error();
      e.where = fmt::format("pendulum {}: {}", c + 1, e.where);
      return e;
    }
    model.balance[c] = *balance;
  }
  return model;
}

Vec2 PlanarPendulum::Com(const models::CartPendulumParams& p) const {
  return {axes[0].MassPosition(p), axes[1].MassPosition(p)};
}

Vec2 PlanarPendulum::ComVelocity(const models::CartPendulumParams& p) const {
  return {axes[0].MassVelocity(p), axes[1].MassVelocity(p)};
}

Vec2 PlanarPendulum::Cart() const { return {axes[0].position, axes[1].position}; }

CipcState MakeCipcState(const std::array<Vec2, 2>& com, const std::array<Vec2, 2>& velocity) {
  CipcState state;
  for (int c = 0; c < 2; ++c) {
    for (int a = 0; a < 2; ++a) {
      state.pendulums[c].axes[a] = {.position = com[c][a], .velocity = velocity[c][a]};
    }
  }
  return state;
}

CipcStepInfo StepCipc(const CipcModel& model, const std::array<InteractionParams, 2>& params,
                      double dt, CipcState& state) {
  CipcStepInfo info;
  const std::array<Vec2, 2> com{state.pendulums[0].Com(model.pendulums[0]),
                                state.pendulums[1].Com(model.pendulums[1])};
  for (int c = 0; c < 2; ++c) {
    // local frame (Eq. 1) and desired velocity (Eqs. 2, 4, 5)
    info.frames[c] = MakeLocalFrame(com[c], com[1 - c]);
    const Vec2 velocity = state.pendulums[c].ComVelocity(model.pendulums[c]);
    info.desired[c] = InteractionControl(model.gains, params[c], info.frames[c], velocity);
  }
  for (int c = 0; c < 2; ++c) {
    // balance per world axis: u = −K (z − ẑ)  (Eq. 3)
    for (int a = 0; a < 2; ++a) {
      models::CartPendulumState& s = state.pendulums[c].axes[a];
      const double force = models::BalanceForce(model.balance[c], s, info.desired[c].velocity[a]);
      if (model.dynamics == PendulumDynamics::kLinear) {
        models::StepLinearCartPendulum(model.pendulums[c], force, dt, s);
      } else {
        models::StepCartPendulum(model.pendulums[c], force, dt, s);
      }
    }
  }
  return info;
}

}  // namespace tandem::cipc
