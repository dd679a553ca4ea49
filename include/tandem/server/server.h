// The live server (paper section 5.1, Fig. 4): one process owns the simulation; performers
// stream poses in, viewers receive the world state, controllers send commands, all over
// WebSocket (docs/protocol.md), and plain HTTP serves the web viewer.
//
// Threads: a simulation thread steps the LiveWorld at its fixed timestep, paced by the wall
// clock, and publishes the state at `publish_rate` (and right after a performer's frame enters
// the target when `publish_on_input`); one network thread runs every connection. They meet only
// in bounded queues that drop the oldest entry when full, so a slow client costs memory nowhere.
// This header keeps Boost out of its includers (the implementation is behind a pointer).
//
// Usage:
//   auto server = server::Server::Start(spec);   // Result<Server>: bound and running
//   std::printf("listening on %s\n", server->url().c_str());
//   server->Stop();                              // or let the destructor stop it
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/control/simulation.h"
#include "tandem/core/error.h"
#include "tandem/core/math.h"
#include "tandem/recognition/example_clock.h"
#include "tandem/runtime/scene_setup.h"
#include "tandem/server/protocol.h"
#include "tandem/server/scene_performer.h"

namespace tandem::server {

class LiveWorld;

// A source of live poses the simulation thread runs (a CIPC scene: the coupled pendulums of
// `tandem cipc`, steered from the viewer's arrow keys). Called on the simulation thread only.
class LiveDriver {
 public:
  virtual ~LiveDriver() = default;
  // Before every physics step: set the characters' live poses due by world.time()
  // (LiveWorld::SetLivePose).
  virtual void Advance(LiveWorld& world) = 0;
  // A steer command from a controller.
  virtual void Steer(const SteerCommand& command, LiveWorld& world) = 0;
  // The world was rebuilt (a reset command): start over.
  virtual void Reset(LiveWorld& world) = 0;
};

struct ServerSpec {
  control::SimulationSpec simulation;
  std::vector<Transform> placements;  // empty or (ncharacters), see LiveWorld::Create
  // empty or (ncharacters): recognizers driving LS characters' q_exp, see LiveWorld::Create
  std::vector<std::optional<recognition::PhaseFollowerSpec>> ls_follow;
  // empty or (ncharacters): what drives dynamic LS characters no performer drives, see
  // LiveWorld::Create
  std::vector<std::optional<ScenePerformer>> scene_performers;
  // empty or (ncharacters): the supervised characters' supervisors, see LiveWorld::Create
  std::vector<std::optional<runtime::SupervisorSetup>> supervisors;
  std::string host = "127.0.0.1";    // the address to bind; loopback unless asked otherwise
  int port = 8080;                   // 0: the system picks a free port (see Server::port)
  std::filesystem::path viewer_dir;  // files served over HTTP; empty: no viewer
  double publish_rate = 60;          // [Hz] state messages to viewers, (0, 1000]
  // also publish at the first step after a performer frame entered the target (latency), at
  // most once per `min_publish_interval` [s]
  bool publish_on_input = true;
  double min_publish_interval = 0.002;
  std::size_t max_message_bytes = 1 << 20;  // larger incoming messages are a fault
  double idle_timeout = 10;                 // [s] silence (no pong) after which a peer is dropped
  double handshake_timeout = 5;             // [s] to send the HTTP request and the hello
  std::size_t send_queue_limit = 8;         // messages waiting per connection; oldest dropped
  std::size_t inbox_limit = 64;             // commands and frames waiting for the simulation
  bool start_paused = false;
  std::shared_ptr<LiveDriver> driver;  // optional; steer commands are refused without one
  // one line per fault and per connection event; default: stderr
  std::function<void(std::string_view)> log;
};

struct ServerStats {
  double sim_time = 0;                // [s]
  double wall_time = 0;               // [s] since start
  double realtime_factor = 0;         // sim time / wall time over the last second
  std::int64_t steps = 0;             // physics steps taken
  std::int64_t missed_steps = 0;      // steps skipped because the loop fell behind the wall clock
  std::int64_t publishes = 0;         // state messages built
  std::int64_t dropped_messages = 0;  // outgoing messages dropped from full queues
  std::int64_t dropped_inbox = 0;     // incoming frames/commands dropped from the full inbox
  std::int64_t faults = 0;            // connections closed for a protocol fault
  int performers = 0, viewers = 0, controllers = 0;  // open, after the hello
  double sim_cpu_seconds = 0;                        // CPU time of the simulation thread
  double net_cpu_seconds = 0;                        // CPU time of the network thread
};

class Server {
 public:
  // Builds the world, binds host:port and starts both threads. Fails with the reason on a bad
  // scene, a bad address or a port in use.
  static Result<Server> Start(ServerSpec spec);

  Server(Server&&) noexcept;
  Server& operator=(Server&&) noexcept;
  ~Server();  // Stop()

  int port() const;
  std::string url() const;  // "http://HOST:PORT"
  ServerStats stats() const;
  // Closes every connection and joins the threads; idempotent.
  void Stop();

  struct Impl;  // opaque: the implementation's connections reach it

 private:
  explicit Server(std::shared_ptr<Impl> impl);
  std::shared_ptr<Impl> impl_;
};

}  // namespace tandem::server
