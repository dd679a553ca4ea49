#include "cipc_live.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace tandem::apps {
namespace {

constexpr double kMaxDistanceOffset = 1.0;  // [m] |D|: beyond it the pair leaves the capture
constexpr double kMaxTurnOffset = 1.5;      // [rad/s] |W|

}  // namespace

Result<std::shared_ptr<CipcDriver>> CipcDriver::Create(CipcSession session,
                                                       control::SimulationSpec* spec,
                                                       std::vector<Transform>* placements) {
  std::shared_ptr<CipcDriver> driver(new CipcDriver(std::move(session)));
  const char* names[] = {"a", "b"};
  for (int c = 0; c < 2; ++c) {
    auto ch = cipc::PrepareCharacter(driver->session_.clips[c].motion,
                                     driver->session_.take_paths[c], driver->mapping_);
    if (!ch) return ch.error();
    driver->characters_[c] = std::move(*ch);
    // the simulated character: the take itself (until the first live frame), on the floor
    auto setup = control::PrepareCharacter(names[c], driver->session_.clips[c].motion);
    if (!setup) return setup.error();
    setup->loop = true;
    spec->characters.push_back(std::move(*setup));
    // live frames are in the take's frame: its floor goes to z = 0, nothing else moves, so the
    // two stay in the one world frame they were captured in
    placements->push_back(Transform{Quat::Identity(), Vec3(0, 0, -driver->characters_[c]->floor)});
  }
  if (auto st = driver->Restart(); !st) return st.error();
  return driver;
}

Status CipcDriver::Restart() {
  const cipc::PlannerOptions options{.distance_offset = distance_offset_,
                                     .turn_offset = turn_offset_};
  auto replay =
      cipc::InteractionPlanner::Create(session_.reference, {.online_optimization = false});
  if (!replay) return replay.error();
  auto planner = cipc::InteractionPlanner::Create(session_.reference, options);
  if (!planner) return planner.error();
  replay_.emplace(std::move(*replay));
  planner_.emplace(std::move(*planner));
  mappers_.clear();
  for (int c = 0; c < 2; ++c) {
    mappers_.emplace_back(*characters_[c], cipc::MappingMode::kFootsteps, mapping_);
  }
  frame_ = -1;
  return {};
}

void CipcDriver::RestartOrNote(server::LiveWorld& world) {
  stalled_ = false;
  if (auto st = Restart(); !st) {
    stalled_ = true;
    world.Note("cipc", "", "cannot start the take again: " + st.error().message());
  }
}

void CipcDriver::Advance(server::LiveWorld& world) {
  const int n = session_.reference.num_frames();
  const double rate = session_.reference.frame_rate;
  // every capture frame due by now is planned and mapped in order (the mapper's footsteps need
  // each frame); the last one becomes the live pose
  const int due = static_cast<int>(std::floor((world.time() - start_time_) * rate + 1e-9));
  if (stalled_ || due <= frame_) return;
  std::array<cipc::MappedFrame, 2> mapped;
  while (frame_ < due) {
    if (frame_ + 1 >= n) {
      // the take is over: start again, offsets kept
      RestartOrNote(world);
      start_time_ = world.time();
      world.Note("cipc", "", "end of the take; the pendulums start again");
      return;
    }
    if (frame_ >= 0) {
      replay_->Step();
      planner_->Step();
    }
    ++frame_;
    const auto ref = cipc::MakePendulumFrames(session_.reference.model, replay_->current().state);
    const auto plan = cipc::MakePendulumFrames(session_.reference.model, planner_->current().state);
    for (int c = 0; c < 2; ++c) mapped[c] = mappers_[c].Map(frame_, ref[c], plan[c]);
  }
  for (int c = 0; c < 2; ++c) {
    server::PoseFrame pose{
        .seq = seq_, .time = frame_ / rate, .root = mapped[c].pose.translations[0]};
    pose.rotations = mapped[c].pose.rotations;
    world.SetLivePose(c, pose, rate);
  }
  ++seq_;
}

void CipcDriver::Steer(const server::SteerCommand& command, server::LiveWorld& world) {
  distance_offset_ =
      std::clamp(distance_offset_ + command.distance, -kMaxDistanceOffset, kMaxDistanceOffset);
  turn_offset_ = std::clamp(turn_offset_ + command.turn, -kMaxTurnOffset, kMaxTurnOffset);
  planner_->SetOffsets(distance_offset_, turn_offset_);
  world.Note("steer", "a",
             fmt::format("distance offset {:+.2f} m, turn offset {:+.2f} rad/s", distance_offset_,
                         turn_offset_));
}

void CipcDriver::Reset(server::LiveWorld& world) {
  distance_offset_ = 0;
  turn_offset_ = 0;
  start_time_ = world.time();
  RestartOrNote(world);
}

}  // namespace tandem::apps
