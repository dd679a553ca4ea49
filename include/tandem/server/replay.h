// replay.html: the web viewer with a run's frames and its scripts inlined, a single file that
// opens from file:// with no server (a timeline scrubber instead of live controls).
//
// Usage (tandem run):
//   server::ReplayRecorder replay(sim);
//   each output frame: replay.Record(sim, events);
//   auto html = replay.Html(viewer_dir);   // Result<std::string>
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "tandem/control/simulation.h"
#include "tandem/core/error.h"
#include "tandem/server/state_json.h"

namespace tandem::server {

class ReplayRecorder {
 public:
  explicit ReplayRecorder(const control::Simulation& sim, double frame_rate = 60);
  // The simulation's state now; `events` are those since the last frame. `ls` is empty or holds
  // per character its LS policy's view now (nullptr for one without a policy).
  void Record(const control::Simulation& sim, std::span<const control::SimulationEvent> events,
              std::span<const LsView* const> ls = {});
  int num_frames() const { return static_cast<int>(frames_.size()); }
  // The page: viewer_dir's index.html with viewer.js and the frames inlined. Fails if the
  // viewer was not built (no files in viewer_dir).
  Result<std::string> Html(const std::filesystem::path& viewer_dir) const;

 private:
  std::string scene_;
  std::vector<std::string> frames_;
  double frame_rate_ = 60;
};

}  // namespace tandem::server
