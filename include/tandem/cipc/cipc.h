// The coupled inverted pendulums on carts (CIPC): two pendulum-on-cart models, one per character,
// each balanced by LQR with a velocity reference per horizontal axis, coupled by the interaction
// controller (coupled-inverted-pendulum.txt, Section 4).
//
// Each character's pendulum is simulated along the world X and Y axes independently (the paper's
// two planar pendulums per character). Both axes share one LQR gain, so applying Eq. 3 per world
// axis equals applying it along the rotating forward/lateral axes of the local frame.
#pragma once

#include <array>
#include <cstdint>

#include "tandem/cipc/interaction.h"
#include "tandem/core/error.h"
#include "tandem/models/balance.h"
#include "tandem/models/cart_pendulum.h"

namespace tandem::cipc {

// Which pendulum dynamics the CIPC simulates.
//   kLinear: the paper's state-space model ṡ = A s + B u (Section 4.2), the one the LQR is designed
//     on, so the balance loop is exactly the stable closed loop the Riccati solve promises for any
//     lean. The default: the fitted reference trajectories lean up to 0.5 rad, where the exact
//     pendulum is far enough from its linearization that a 5 cm edit of d̂ made it fall
//     (docs/cipc.md, "Synthesis").
//   kExact: the Lagrange equations of cart_pendulum.h (kept for comparison and tests).
enum class PendulumDynamics : std::uint8_t { kLinear, kExact };

struct CipcSpec {
  std::array<models::CartPendulumParams, 2> pendulums;  // per character (length = COM height)
  models::BalanceWeights weights;                       // LQR weights, both characters
  InteractionGains gains;
  PendulumDynamics dynamics = PendulumDynamics::kLinear;
};

struct CipcModel {
  std::array<models::CartPendulumParams, 2> pendulums;
  std::array<models::BalanceController, 2> balance;  // K per character (both axes)
  InteractionGains gains;
  PendulumDynamics dynamics = PendulumDynamics::kLinear;
};

// Designs both balance controllers. Fails if a pendulum's parameters or the weights are invalid
// or a gain is not positive.
Result<CipcModel> MakeCipcModel(const CipcSpec& spec);

// One character's pendulum: a planar pendulum on a cart per world axis (0 = X, 1 = Y).
struct PlanarPendulum {
  std::array<models::CartPendulumState, 2> axes;

  Vec2 Com(const models::CartPendulumParams& p) const;          // [m] the point mass, ground
  Vec2 ComVelocity(const models::CartPendulumParams& p) const;  // [m/s]
  Vec2 Cart() const;                                            // [m] the cart, on the ground
};

struct CipcState {
  std::array<PlanarPendulum, 2> pendulums;
};

// Both pendulums upright with their point mass at `com` [m] moving at `velocity` [m/s].
CipcState MakeCipcState(const std::array<Vec2, 2>& com, const std::array<Vec2, 2>& velocity);

// What the controller did in one step, per character.
struct CipcStepInfo {
  std::array<LocalFrame, 2> frames;
  std::array<DesiredMotion, 2> desired;
};

// Advances both pendulums by dt [s]: local frames from the current COMs (Eq. 1), desired
// velocities (Eqs. 2, 4, 5), cart forces (Eq. 3, held over the step), RK4 on the model's dynamics.
CipcStepInfo StepCipc(const CipcModel& model, const std::array<InteractionParams, 2>& params,
                      double dt, CipcState& state);

}  // namespace tandem::cipc
