// Scenario benchmark of the live server on loopback (issue 4): P performers stream the project's
// walking clip at 60 Hz into P characters, V viewers receive the state. Measures the latency
// from a performer's frame being sent to a viewer receiving the first state that reflects it
// (state.characters[i].performer_seq >= seq), the loop's missed steps, and the server's CPU
// per client (CPU of its two threads with clients, minus the CPU without, over the clients).
// Usage: server_bench [--performers 4] [--viewers 16] [--seconds 10] [--csv FILE]
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include "tandem/server/protocol.h"
#include "tandem/server/server.h"
#include "test_scene.h"
#include "ws_client.h"

namespace {

using namespace tandem;
using Clock = std::chrono::steady_clock;

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

double ServerCpu(const server::Server& s) {
  const server::ServerStats st = s.stats();
  return st.sim_cpu_seconds + st.net_cpu_seconds;
}

}  // namespace

int main(int argc, char** argv) {
  int performers = 4, viewers = 16;
  double seconds = 10;
  std::string csv;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--performers") performers = std::atoi(argv[i + 1]);
    if (a == "--viewers") viewers = std::atoi(argv[i + 1]);
    if (a == "--seconds") seconds = std::atof(argv[i + 1]);
    if (a == "--csv") csv = argv[i + 1];
  }
  performers = std::clamp(performers, 1, 4);

  server::ServerSpec spec{.simulation = tandem::testing::WalkSpec(performers), .port = 0};
  spec.log = [](std::string_view line) {
    if (line.find("fault") != std::string_view::npos) {
      std::fprintf(stderr, "server: %.*s\n", static_cast<int>(line.size()), line.data());
    }
  };
  auto server = server::Server::Start(std::move(spec));
  if (!server) {
    std::fprintf(stderr, "%s\n", server.error().message().c_str());
    return 1;
  }
  const int port = server->port();

  // baseline: the loop alone
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const double cpu0 = ServerCpu(*server);
  const auto t0 = Clock::now();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const double idle_cpu =
      (ServerCpu(*server) - cpu0) / std::chrono::duration<double>(Clock::now() - t0).count();
  const server::ServerStats before = server->stats();

  // send times per performer and seq
  const int max_frames = static_cast<int>(seconds * 60) + 600;
  std::vector<std::vector<std::atomic<std::int64_t>>> sent(performers);
  for (auto& s : sent) s = std::vector<std::atomic<std::int64_t>>(max_frames);
  std::atomic<bool> run{true};
  std::mutex samples_mutex;
  std::vector<double> latencies;  // [ms]
  std::atomic<int> ready{0};

  std::vector<std::thread> threads;
  const char* names[] = {"actor", "other", "third", "fourth"};
  for (int v = 0; v < viewers; ++v) {
    threads.emplace_back([&] {
      tandem::testing::WsClient c;
      if (!c.Connect(port, "/view") || !c.SendText(R"({"type":"hello","protocol":1})")) return;
      c.ReadUntil("\"scene\"");
      ++ready;
      std::vector<std::int64_t> seen(performers, -1);
      std::vector<double> mine;
      while (run) {
        auto m = c.Read(std::chrono::milliseconds(1000));
        if (!m) continue;
        const auto now = Clock::now().time_since_epoch().count();
        // performer_seq of each character, in order
        std::size_t at = 0;
        for (int p = 0; p < performers; ++p) {
          at = m->find("\"performer_seq\":", at);
          if (at == std::string::npos) break;
          at += 16;
          std::int64_t seq = -1;
          std::from_chars(m->data() + at, m->data() + m->size(), seq);
          if (seq > seen[p] && seq >= 0 && seq < max_frames) {
            const std::int64_t t = sent[p][seq].load();
            if (t > 0) mine.push_back(1e-6 * static_cast<double>(now - t));
            seen[p] = seq;
          }
        }
      }
      std::lock_guard lock(samples_mutex);
      latencies.insert(latencies.end(), mine.begin(), mine.end());
    });
  }
  while (ready < viewers) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const double cpu1 = ServerCpu(*server);
  const auto t1 = Clock::now();
  const server::ServerStats start_stats = server->stats();
  const anim::Motion& clip = tandem::testing::WalkClip();
  for (int p = 0; p < performers; ++p) {
    threads.emplace_back([&, p] {
      tandem::testing::WsClient c;
      if (!c.Connect(port, "/perform")) return;
      c.SendText(
          fmt::format(R"({{"type":"hello","protocol":1,"character":"{}","rate":60}})", names[p]));
      c.ReadUntil("\"welcome\"");
      // acks stay unread (a few kB in the socket; Beast streams are not for two threads)
      // stagger the performers over a frame
      const auto start = Clock::now() + std::chrono::microseconds(16667 * p / performers);
      for (int seq = 0; run && seq < max_frames; ++seq) {
        std::this_thread::sleep_until(start + std::chrono::microseconds(16667LL * seq));
        const int f = (seq * static_cast<int>(clip.frame_rate) / 60) % clip.num_frames;
        server::PoseFrame frame{.seq = static_cast<std::uint32_t>(seq),
                                .root = clip.translation_frames()(f, 0) + Vec3(0, 3.0 * p, 0)};
        for (int j = 0; j < clip.num_joints(); ++j)
          frame.rotations.push_back(clip.rotation_frames()(f, j));
        const std::string bytes = server::EncodePoseFrame(frame);
        sent[p][seq] = Clock::now().time_since_epoch().count();
        if (!c.SendBinary(bytes)) break;
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const double busy_cpu =
      (ServerCpu(*server) - cpu1) / std::chrono::duration<double>(Clock::now() - t1).count();
  const server::ServerStats end_stats = server->stats();
  run = false;
  for (auto& t : threads) t.join();

  const double steps = static_cast<double>((end_stats.steps - start_stats.steps) +
                                           (end_stats.missed_steps - start_stats.missed_steps));
  const double missed = static_cast<double>(end_stats.missed_steps - start_stats.missed_steps);
  const int clients = performers + viewers;
  const double p50 = Percentile(latencies, 0.5), p99 = Percentile(latencies, 0.99);
  std::printf("server_bench: %d performers, %d viewers, %.0f s, %zu latency samples\n", performers,
              viewers, seconds, latencies.size());
  std::printf("  latency frame -> viewer state: p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", p50, p99,
              Percentile(latencies, 1.0));
  std::printf(
      "  missed steps: %.0f of %.0f (%.3f %%); real-time factor %.3f; %lld states; "
      "%lld dropped messages; %lld faults\n",
      missed, steps, steps > 0 ? 100 * missed / steps : 0.0, end_stats.realtime_factor,
      static_cast<long long>(end_stats.publishes - start_stats.publishes),
      static_cast<long long>(end_stats.dropped_messages), static_cast<long long>(end_stats.faults));
  std::printf(
      "  server CPU: %.1f %% of a core idle (the loop), %.1f %% with clients: "
      "%.2f %% per client\n",
      100 * idle_cpu, 100 * busy_cpu, 100 * (busy_cpu - idle_cpu) / clients);
  (void)before;
  if (!csv.empty()) {
    std::ofstream out(csv);
    out << "performers,viewers,seconds,samples,latency_p50_ms,latency_p99_ms,missed_steps,steps,"
           "idle_cpu_core,busy_cpu_core,cpu_per_client_core\n"
        << performers << ',' << viewers << ',' << seconds << ',' << latencies.size() << ',' << p50
        << ',' << p99 << ',' << missed << ',' << steps << ',' << idle_cpu << ',' << busy_cpu << ','
        << (busy_cpu - idle_cpu) / clients << '\n';
  }
  const bool ok = p50 <= 5 && p99 <= 20 && (steps <= 0 || missed / steps <= 0.01);
  std::printf("  targets (p50 <= 5 ms, p99 <= 20 ms, <= 1 %% missed): %s\n",
              ok ? "met" : "NOT met");
  return 0;
}
