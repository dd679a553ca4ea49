// `tandem serve` as a process: the "listening on" line with --port 0, a clear error for a port
// in use, a clean exit on SIGINT and SIGTERM.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "mocap_data.h"
#include "ws_client.h"

namespace {

struct Child {
  pid_t pid = -1;
  int out = -1;  // stdout
  int err = -1;  // stderr
};

Child Spawn(const std::vector<std::string>& args) {
  int out[2], err[2];
  if (pipe(out) != 0 || pipe(err) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], 1);
    dup2(err[1], 2);
    close(out[0]);
    close(err[0]);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(out[1]);
  close(err[1]);
  return {pid, out[0], err[0]};
}

// reads fd until `pattern` matches or `seconds` pass
std::string ReadUntil(int fd, const std::string& needle, double seconds) {
  std::string text;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (text.find(needle) == std::string::npos && std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 100) <= 0) continue;
    char buf[512];
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  return text;
}

int WaitExit(pid_t pid, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < end) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    usleep(20000);
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -2;  // did not exit in time
}

// The port a `tandem serve --port 0` child says it listens on, within `seconds`; 0 if it says
// nothing of the kind, with what it printed (and its first line of stderr) in `printed`.
int ListeningPort(const Child& c, double seconds, std::string& printed) {
  printed = ReadUntil(c.out, "\n", seconds);
  const std::string prefix = "listening on http://127.0.0.1:";
  const auto at = printed.find(prefix);
  if (at == std::string::npos) {
    printed += ReadUntil(c.err, "\n", 1);
    return 0;
  }
  return std::atoi(printed.c_str() + at + prefix.size());
}

std::string Scene() {
  return (tandem::testing::SourceDir() / "examples" / "ball_hit.toml").string();
}

TEST(ServeCli, ListensOnAFreePortAndStopsOnSignals) {
  for (int sig : {SIGINT, SIGTERM}) {
    Child c = Spawn({TANDEM_CLI_PATH, "serve", Scene(), "--port", "0", "--quiet"});
    ASSERT_GT(c.pid, 0);
    std::string out;
    const int port = ListeningPort(c, 60, out);
    ASSERT_GT(port, 0) << out;

    // a second server on that port: one clear line, exit 1
    Child second = Spawn({TANDEM_CLI_PATH, "serve", Scene(), "--port", std::to_string(port)});
    const std::string err = ReadUntil(second.err, "\n", 60);
    EXPECT_EQ(WaitExit(second.pid, 30), 1);
    EXPECT_NE(err.find("in use"), std::string::npos) << err;
    EXPECT_NE(err.find(std::to_string(port)), std::string::npos) << err;

    kill(c.pid, sig);
    EXPECT_EQ(WaitExit(c.pid, 10), 0) << "signal " << sig;
    const std::string summary = ReadUntil(c.err, "\n", 1);
    EXPECT_NE(summary.find(sig == SIGINT ? "interrupted" : "terminated"), std::string::npos)
        << summary;
    close(c.out);
    close(c.err);
    close(second.out);
    close(second.err);
  }
}

TEST(ServeCli, BadSceneIsOneLine) {
  Child c = Spawn({TANDEM_CLI_PATH, "serve", "/nonexistent/scene.toml", "--port", "0"});
  const std::string err = ReadUntil(c.err, "\n", 30);
  EXPECT_EQ(WaitExit(c.pid, 30), 1);
  EXPECT_NE(err.find("scene.toml"), std::string::npos) << err;
}

// Neither a scene nor --cipc, or both: one line saying what serve needs.
TEST(ServeCli, NeedsASceneOrACipcModel) {
  for (std::vector<std::string> args :
       {std::vector<std::string>{TANDEM_CLI_PATH, "serve", "--port", "0"},
        {TANDEM_CLI_PATH, "serve", "scene.toml", "--cipc", "model.json", "--port", "0"}}) {
    Child c = Spawn(args);
    const std::string err = ReadUntil(c.err, "\n", 30);
    EXPECT_EQ(WaitExit(c.pid, 30), 1);
    EXPECT_NE(err.find("needs a scene file or --cipc MODEL.json"), std::string::npos) << err;
  }
}

// Issue 6's live CIPC scene: `tandem serve --cipc model.json` re-synthesizes the salsa pair
// frame by frame; a controller's steer command (the viewer's arrow keys) widens the desired
// distance and the pair's spacing follows, against the same server unsteered.
double MeanSpacing(const std::string& model, bool steer, double from, double to) {
  using namespace std::chrono_literals;
  using nlohmann::json;
  Child c = Spawn({TANDEM_CLI_PATH, "serve", "--cipc", model, "--port", "0", "--quiet"});
  EXPECT_GT(c.pid, 0);
  std::string out;
  const int port = ListeningPort(c, 120, out);
  EXPECT_GT(port, 0) << out;
  if (port <= 0) return NAN;
  tandem::testing::WsClient viewer, control;
  EXPECT_TRUE(viewer.Connect(port, "/view"));
  EXPECT_TRUE(viewer.SendText(R"({"type":"hello","protocol":1,"client":"test"})"));
  const auto scene = viewer.ReadUntil("\"scene\"");
  EXPECT_TRUE(scene && scene->find("\"a\"") != std::string::npos &&
              scene->find("\"b\"") != std::string::npos);
  if (steer) {
    EXPECT_TRUE(control.Connect(port, "/control"));
    EXPECT_TRUE(control.SendText(R"({"type":"hello","protocol":1})"));
    EXPECT_TRUE(control.SendText(R"({"type":"steer","distance":0.5})"));
  }
  double sum = 0;
  int count = 0;
  bool steered = false;
  for (int i = 0; i < 20000; ++i) {
    const auto m = viewer.ReadUntil("\"state\"", 5000ms);
    if (!m) break;
    const json state = json::parse(*m);
    steered = steered || m->find("distance offset +0.50 m") != std::string::npos;
    const double t = state["time"].get<double>();
    if (t > to) break;
    if (t < from) continue;
    const auto& a = state["characters"][0]["target"];
    const auto& b = state["characters"][1]["target"];
    sum += std::hypot(a[0].get<double>() - b[0].get<double>(),
                      a[1].get<double>() - b[1].get<double>());
    ++count;
  }
  EXPECT_EQ(steered, steer);
  kill(c.pid, SIGTERM);
  EXPECT_EQ(WaitExit(c.pid, 10), 0);
  close(c.out);
  close(c.err);
  EXPECT_GT(count, 10);
  return count ? sum / count : NAN;
}

TEST(ServeCli, CipcSceneSteersThePair) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("tandem_serve_cipc_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string model = (dir / "model.json").string();
  const auto mocap = [](const char* name) { return (tandem::testing::MocapDir() / name).string(); };
  Child analyze =
      Spawn({TANDEM_CLI_PATH, "cipc", "analyze", mocap("cmu_60_10_salsa_take10_personA_scaled.bvh"),
             mocap("cmu_61_10_salsa_take10_personB_scaled.bvh"), "-o", model, "--quiet"});
  ASSERT_EQ(WaitExit(analyze.pid, 300), 0) << ReadUntil(analyze.err, "\n", 1);
  close(analyze.out);
  close(analyze.err);
  // pelvis spacing over the same simulated window, 1.5 to 3 s after the steer
  const double plain = MeanSpacing(model, false, 1.5, 3.0);
  const double wider = MeanSpacing(model, true, 1.5, 3.0);
  RecordProperty("spacing_plain_m", std::to_string(plain));
  RecordProperty("spacing_steered_m", std::to_string(wider));
  EXPECT_GT(wider - plain, 0.25) << plain << " -> " << wider;
  fs::remove_all(dir);
}

// Issue 5: with no performer connected, `tandem serve examples/hang_letgo.toml` plays the
// scene's performer through the LS policy with what the simulated body touches (as `tandem run`
// does): after letting go, the body lands standing and its landed legs stop following the hanging
// example (x = 0). Stepped from paused, so the 5.5 s take a fraction of that.
TEST(ServeCli, UndrivenLsCharacterLandsOnTheFeetItTouchesWith) {
  using namespace std::chrono_literals;
  using nlohmann::json;
  const std::string scene =
      (tandem::testing::SourceDir() / "examples" / "hang_letgo.toml").string();
  Child c = Spawn({TANDEM_CLI_PATH, "serve", scene, "--port", "0", "--paused", "--quiet"});
  ASSERT_GT(c.pid, 0);
  std::string out;
  const int port = ListeningPort(c, 120, out);
  ASSERT_GT(port, 0) << out;
  tandem::testing::WsClient viewer, control;
  ASSERT_TRUE(viewer.Connect(port, "/view"));
  ASSERT_TRUE(viewer.SendText(R"({"type":"hello","protocol":1,"client":"test"})"));
  ASSERT_TRUE(control.Connect(port, "/control"));
  ASSERT_TRUE(control.SendText(R"({"type":"hello","protocol":1})"));
  // the figures of the latest state at or after `until` [s] of simulated time, stepping there
  double x_max = 0, pelvis = 0, now = 0;
  const auto step_to = [&](double until) {
    const long steps = std::lround((until - now) / 0.001);  // the scene's timestep
    now = until;
    EXPECT_TRUE(control.SendText(R"({"type":"step","steps":)" + std::to_string(steps) + "}"));
    for (int i = 0; i < 10000; ++i) {
      const auto m = viewer.ReadUntil("\"state\"", 5000ms);
      if (!m) break;
      const json state = json::parse(*m);
      if (state["time"].get<double>() < until - 1e-6) continue;
      const json& ch = state["characters"][0];
      if (!ch.contains("ls")) return false;
      x_max = 0;
      for (const json& x : ch["ls"]["x"]) x_max = std::max(x_max, x.get<double>());
      pelvis = ch["bodies"][2].get<double>();
      return true;
    }
    return false;
  };
  ASSERT_TRUE(step_to(3.0)) << "no LS figures while hanging";
  EXPECT_GT(x_max, 0.95) << "the hanging legs do not follow the example";
  EXPECT_GT(pelvis, 1.2) << "not hanging";
  // landed at 3.8 s on its own feet, it finds its balance in a step or two (tandem run's test)
  ASSERT_TRUE(step_to(5.5)) << "no LS figures after landing";
  RecordProperty("landed_x_max", std::to_string(x_max));
  RecordProperty("landed_pelvis_m", std::to_string(pelvis));
  EXPECT_LT(x_max, 0.05) << "the landed legs still follow the example";
  EXPECT_GT(pelvis, 0.8) << "the body did not land standing";
  kill(c.pid, SIGTERM);
  EXPECT_EQ(WaitExit(c.pid, 10), 0);
  close(c.out);
  close(c.err);
}

}  // namespace

// `tandem perform` streams a capture to `tandem serve` as a live performer: the report counts
// the frames sent and the acks that came back; a character the scene lacks and a port nobody
// listens on are one line each.
TEST(PerformCli, StreamsACaptureToServeAndReportsRoundTrips) {
  Child server = Spawn({TANDEM_CLI_PATH, "serve", Scene(), "--port", "0", "--quiet"});
  ASSERT_GT(server.pid, 0);
  std::string out;
  const int port = ListeningPort(server, 60, out);
  ASSERT_GT(port, 0) << out;
  const std::string address = "ws://127.0.0.1:" + std::to_string(port) + "/perform";
  const std::string clip = (tandem::testing::SourceDir() / "examples" / "walk_wave.bvh").string();

  Child perform = Spawn({TANDEM_CLI_PATH, "perform", clip, "--server", address, "--character",
                         "actor", "--duration", "1", "--json"});
  const std::string report_text = ReadUntil(perform.out, "}", 60);
  ASSERT_EQ(WaitExit(perform.pid, 60), 0) << report_text << ReadUntil(perform.err, "\n", 1);
  const nlohmann::json report = nlohmann::json::parse(report_text);
  // walk_wave.bvh is 30 Hz: about 30 frames in 1 s, each acknowledged once a step used it
  EXPECT_GE(report["frames_sent"].get<int>(), 25) << report.dump();
  EXPECT_GE(report["acks"].get<int>(), 10) << report.dump();
  EXPECT_GT(report["round_trip_ms_p50"].get<double>(), 0) << report.dump();
  EXPECT_LT(report["round_trip_ms_p50"].get<double>(), 500) << report.dump();
  close(perform.out);
  close(perform.err);

  // perform as `character`, which must fail: its one line of stderr, after it exited with 1
  const auto one_line_failure = [&](const std::string& character) {
    Child c = Spawn({TANDEM_CLI_PATH, "perform", clip, "--server", address, "--character",
                     character, "--duration", "1"});
    const std::string err = ReadUntil(c.err, "\n", 30);
    EXPECT_EQ(WaitExit(c.pid, 30), 1) << err;
    close(c.out);
    close(c.err);
    return err;
  };
  const std::string refused = one_line_failure("nobody");
  EXPECT_NE(refused.find("refused"), std::string::npos) << refused;
  EXPECT_NE(refused.find("nobody"), std::string::npos) << refused;

  kill(server.pid, SIGTERM);
  EXPECT_EQ(WaitExit(server.pid, 10), 0);
  close(server.out);
  close(server.err);

  const std::string unreachable = one_line_failure("actor");
  EXPECT_NE(unreachable.find("cannot connect"), std::string::npos) << unreachable;
}
