// tandem serve SCENE.toml | --cipc MODEL.json [--takes A.bvh B.bvh] [--port 8080] [--host
// 127.0.0.1]
//   [--viewer DIR] [--quiet]
#include <fmt/format.h>
#include <signal.h>

#include <cstdio>
#include <ctime>

#include "cipc_live.h"
#include "commands.h"
#include "tandem/io/scene.h"
#include "tandem/runtime/scene_setup.h"
#include "tandem/server/server.h"

namespace tandem::apps {
namespace {

struct ServeArgs {
  std::string scene;
  std::string host = "127.0.0.1";
  int port = 8080;
  std::string viewer = TANDEM_VIEWER_DIR;  // the viewer bundled at build time
  double publish_rate = 60;
  bool paused = false;
  bool quiet = false;
  std::string cipc;                // model.json: the live CIPC scene instead of a scene file
  std::vector<std::string> takes;  // with cipc: the two takes, else the model's
};

int Serve(const ServeArgs& args) {
  if (args.scene.empty() == args.cipc.empty()) {
    return Fail("tandem serve needs a scene file or --cipc MODEL.json (one of them)");
  }
  control::SimulationSpec simulation;
  std::vector<Transform> placements;
  std::vector<std::optional<recognition::PhaseFollowerSpec>> ls_follow;
  std::vector<std::optional<server::ScenePerformer>> scene_performers;
  std::vector<std::optional<runtime::SupervisorSetup>> supervisors;
  std::shared_ptr<CipcDriver> driver;
  if (!args.cipc.empty()) {
    // the live CIPC scene: the two takes of the model, re-synthesized and steered
    auto session = LoadCipcSession(args.cipc, args.takes);
    if (!session) return Fail(session.error().message());
    auto created = CipcDriver::Create(std::move(*session), &simulation, &placements);
    if (!created) return Fail(created.error().message());
    driver = std::move(*created);
  } else {
    auto scene = io::ReadScene(args.scene);
    if (!scene) return Fail(scene.error().message());
    auto built = runtime::BuildSimulationSpec(*scene);
    if (!built) return Fail(built.error().message());
    simulation = std::move(built->spec);
    placements = std::move(built->placements);
    ls_follow = std::move(built->ls_follow);
    supervisors = std::move(built->supervisors);
    // until a performer connects, an LS character follows the scene's performer, composed with
    // what its simulated body touches (as in `tandem run`)
    for (std::size_t c = 0; c < built->ls_performers.size(); ++c) {
      scene_performers.emplace_back();
      if (built->ls_performers[c].num_frames == 0) continue;
      scene_performers.back() =
          server::ScenePerformer{.motion = std::move(built->ls_performers[c]),
                                 .example_times = std::move(built->ls_example_times[c]),
                                 .following = std::move(built->ls_followed[c])};
    }
  }

  // SIGINT and SIGTERM are taken by this thread only (the server's threads inherit the mask)
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  server::ServerSpec spec{.simulation = std::move(simulation),
                          .placements = std::move(placements),
                          .ls_follow = std::move(ls_follow),
                          .scene_performers = std::move(scene_performers),
                          .supervisors = std::move(supervisors),
                          .host = args.host,
                          .port = args.port,
                          .viewer_dir = args.viewer,
                          .publish_rate = args.publish_rate,
                          .start_paused = args.paused,
                          .driver = driver};
  auto server = server::Server::Start(std::move(spec));
  if (!server) return Fail(server.error().message());
  std::printf("listening on %s\n", server->url().c_str());
  std::fflush(stdout);

  // wait for a signal; every 10 s, one status line
  int received = 0;
  while (received <= 0) {
    const timespec every{10, 0};
    received = sigtimedwait(&signals, nullptr, &every);
    if (received <= 0 && !args.quiet) {
      const server::ServerStats s = server->stats();
      std::fprintf(stderr,
                   "tandem serve: sim %.1f s, real-time factor %.2f, %lld missed steps, %d "
                   "performers, %d viewers\n",
                   s.sim_time, s.realtime_factor, static_cast<long long>(s.missed_steps),
                   s.performers, s.viewers);
    }
  }
  server->Stop();
  const server::ServerStats s = server->stats();
  std::fprintf(stderr,
               "tandem serve: %s; simulated %.2f s in %.2f s, %lld of %lld steps missed, %lld "
               "faults\n",
               received == SIGINT ? "interrupted" : "terminated", s.sim_time, s.wall_time,
               static_cast<long long>(s.missed_steps),
               static_cast<long long>(s.steps + s.missed_steps), static_cast<long long>(s.faults));
  return 0;
}

}  // namespace

CommandRunner AddServeCommand(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd =
      app.add_subcommand("serve", "Run a scene in real time for performers and viewers");
  cmd->add_option("scene", args->scene, "Scene file (TOML, docs/scene-format.md)");
  cmd->add_option("--cipc", args->cipc,
                  "Instead of a scene: the live CIPC scene of a model.json from `tandem cipc "
                  "analyze` (arrow keys in the viewer steer distance and turning)");
  cmd->add_option("--takes", args->takes, "With --cipc: the two takes (default: the model's)")
      ->expected(2);
  cmd->add_option("--host", args->host, "Address to bind (default 127.0.0.1: this machine only)");
  cmd->add_option("--port", args->port, "TCP port; 0 picks a free one (printed)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--viewer", args->viewer, "Folder of the web viewer to serve");
  cmd->add_option("--publish-rate", args->publish_rate, "State messages per second [Hz]")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_flag("--paused", args->paused, "Start paused (resume from the viewer)");
  cmd->add_flag("--quiet", args->quiet, "No periodic status line");
  return [args] { return Serve(*args); };
}

}  // namespace tandem::apps
