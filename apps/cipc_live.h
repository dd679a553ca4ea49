// The live CIPC scene of `tandem serve --cipc model.json` (paper 3, Section 6): the two
// performers of a fitted two-person capture, re-synthesized frame by frame by the interaction
// planner (Eq. 7) and the motion mapper (footsteps, leg IK), drive the two simulated characters'
// targets. A controller's steer command (the viewer's arrow keys) changes the desired distance
// and turning rate; both pendulums answer through their coupling, so the other character
// follows. The take loops: at its end the pendulums start over with the offsets kept.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "cipc_model_file.h"
#include "tandem/cipc/motion_map.h"
#include "tandem/cipc/synth.h"
#include "tandem/control/simulation.h"
#include "tandem/server/live_world.h"
#include "tandem/server/server.h"

namespace tandem::apps {

class CipcDriver final : public server::LiveDriver {
 public:
  // The session's two takes as characters of a simulation (named after the takes' performers,
  // "a" and "b"), and the driver for them. Fails, naming the take, if a take cannot be mapped.
  static Result<std::shared_ptr<CipcDriver>> Create(CipcSession session,
                                                    control::SimulationSpec* spec,
                                                    std::vector<Transform>* placements);

  void Advance(server::LiveWorld& world) override;
  void Steer(const server::SteerCommand& command, server::LiveWorld& world) override;
  void Reset(server::LiveWorld& world) override;

  double distance_offset() const { return distance_offset_; }
  double turn_offset() const { return turn_offset_; }
  const cipc::PlannedFrame& planned() const { return planner_->current(); }

 private:
  explicit CipcDriver(CipcSession session)
      : session_(std::move(session)), mapping_{.total_mass = session_.file.total_mass} {}
  Status Restart();
  // Restart, and a failure (none is expected: the same planners were built at Create) in the
  // world's event log rather than lost; the characters then hold their last poses until a reset
  void RestartOrNote(server::LiveWorld& world);

  CipcSession session_;
  cipc::MappingOptions mapping_;  // both characters' (the model's total mass)
  std::array<std::optional<cipc::CapturedCharacter>, 2> characters_;
  std::optional<cipc::InteractionPlanner> replay_;   // the reference pendulums (no edits)
  std::optional<cipc::InteractionPlanner> planner_;  // the steered ones
  std::vector<cipc::MotionMapper> mappers_;
  double distance_offset_ = 0;  // D [m]
  double turn_offset_ = 0;      // W [rad/s]
  int frame_ = -1;              // capture frame last set as the live pose
  double start_time_ = 0;       // [s] world time of frame 0
  std::uint32_t seq_ = 0;
  bool stalled_ = false;  // a restart failed
};

}  // namespace tandem::apps
