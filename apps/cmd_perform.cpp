// tandem perform CLIP.bvh --server ws://HOST:PORT/perform --character NAME [--loop] [--speed S]
// A stand-in for a live capture device: streams the clip's frames in real time as binary pose
// frames (docs/protocol.md) and measures the round trip to the server's acks.
#include <fmt/format.h>

// clang-format off
// first: Boost 1.74's asio/awaitable.hpp uses std::exchange without including <utility>
#include <utility>
// clang-format on

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "tandem/io/bvh.h"
#include "tandem/server/protocol.h"

namespace tandem::apps {
namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

struct PerformArgs {
  std::string clip;
  std::string server = "ws://127.0.0.1:8080/perform";
  std::string character;
  bool loop = false;
  double speed = 1;
  double scale = 0;
  double duration = 0;  // [s] stop after this much streaming, 0: the clip (or forever with --loop)
  bool json = false;
};

// A string field of a server message, or `fallback`. Not json::value, which throws when the
// field is of another type: the address may be any server, and tandem perform must not crash.
std::string StringOr(const json& message, const char* key, const std::string& fallback) {
  if (!message.is_object()) return fallback;
  const auto it = message.find(key);
  return it != message.end() && it->is_string() ? it->get<std::string>() : fallback;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

int Perform(const PerformArgs& args) {
  io::BvhReadOptions read;
  if (args.scale > 0) read.scale = args.scale;
  auto clip = io::ReadBvh(args.clip, read);
  if (!clip) return Fail(clip.error().message());
  const anim::Motion& motion = clip->motion;
  // ws://HOST:PORT[/PATH]; std::regex trips GCC 12's maybe-uninitialized under -O1 + ASan
  std::string host, port, path = "/perform";
  {
    std::string_view rest = args.server;
    const bool scheme = rest.starts_with("ws://");
    if (scheme) rest.remove_prefix(5);
    const auto slash = rest.find('/');
    if (slash != std::string_view::npos) {
      path = std::string(rest.substr(slash));
      rest = rest.substr(0, slash);
    }
    const auto colon = rest.rfind(':');
    if (colon != std::string_view::npos) {
      host = std::string(rest.substr(0, colon));
      port = std::string(rest.substr(colon + 1));
    }
    if (!scheme || host.empty() || port.empty() ||
        port.find_first_not_of("0123456789") != std::string::npos) {
      return Fail(fmt::format("{}: not a ws://HOST:PORT/perform address", args.server));
    }
  }

  net::io_context ioc;
  websocket::stream<beast::tcp_stream> ws(ioc);
  beast::error_code ec;
  tcp::resolver resolver(ioc);
  const auto endpoints = resolver.resolve(host, port, ec);
  if (ec) return Fail(fmt::format("{}: cannot resolve {}: {}", args.server, host, ec.message()));
  beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(5));
  beast::get_lowest_layer(ws).connect(endpoints, ec);
  if (!ec) beast::get_lowest_layer(ws).socket().set_option(tcp::no_delay(true), ec);
  if (!ec) ws.handshake(host + ":" + port, path, ec);
  if (ec) return Fail(fmt::format("{}: cannot connect: {}", args.server, ec.message()));
  // hello, then the welcome (or the server's reason for refusing)
  ws.write(net::buffer(json{{"type", "hello"},
                            {"protocol", server::kProtocolVersion},
                            {"character", args.character},
                            {"rate", motion.frame_rate * args.speed},
                            {"client", "tandem perform"}}
                           .dump()),
           ec);
  beast::flat_buffer buffer;
  if (!ec) ws.read(buffer, ec);
  if (ec) return Fail(fmt::format("{}: no welcome: {}", args.server, ec.message()));
  beast::get_lowest_layer(ws).expires_never();
  const json welcome = json::parse(beast::buffers_to_string(buffer.data()), nullptr, false);
  if (welcome.is_discarded() || StringOr(welcome, "type", "") != "welcome") {
    const std::string why =
        welcome.is_discarded() ? "not JSON" : StringOr(welcome, "why", "refused");
    return Fail(fmt::format("{}: the server refused: {}", args.server, why));
  }
  buffer.consume(buffer.size());
  // the server's joints by name, from the clip
  std::vector<int> joint_of;
  const auto names = welcome.find("joint_names");
  if (names == welcome.end() || !names->is_array() ||
      !std::all_of(names->begin(), names->end(), [](const json& n) { return n.is_string(); })) {
    return Fail(fmt::format("{}: the welcome has no list of joint names", args.server));
  }
  for (const auto& name : *names) {
    const int j = motion.skeleton.FindJoint(name.get<std::string>());
    if (j < 0) {
      return Fail(fmt::format("{}: the clip has no joint \"{}\" that {} needs", args.clip,
                              name.get<std::string>(), args.character));
    }
    joint_of.push_back(j);
  }

  // stream on a timer; acks come back on the read loop
  std::map<std::uint32_t, Clock::time_point> sent_at;
  std::vector<double> round_trips;  // [ms]
  std::uint32_t seq = 0;
  bool writing = false, done = false;
  std::string out;
  net::steady_timer timer(ioc);
  net::signal_set stop_signals(ioc, SIGINT, SIGTERM);
  const Clock::time_point start = Clock::now();
  const double interval = 1.0 / (motion.frame_rate * args.speed);
  const int frames = motion.num_frames;
  auto finish = [&] {
    if (done) return;
    done = true;
    timer.cancel();
    stop_signals.cancel();
    ws.async_close(websocket::close_code::normal, [](beast::error_code) {});
  };
  std::function<void()> send_next = [&] {
    if (done) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    if ((!args.loop && static_cast<int>(seq) >= frames) ||
        (args.duration > 0 && elapsed >= args.duration)) {
      finish();
      return;
    }
    const int f = static_cast<int>(seq % static_cast<std::uint32_t>(frames));
    server::PoseFrame frame{
        .seq = seq, .time = seq * interval, .root = motion.translation_frames()(f, joint_of[0])};
    for (int j : joint_of) frame.rotations.push_back(motion.rotation_frames()(f, j));
    if (!writing) {  // a frame still in flight: this one is skipped, as a device would
      out = server::EncodePoseFrame(frame);
      sent_at[seq] = Clock::now();
      writing = true;
      ws.binary(true);
      ws.async_write(net::buffer(out), [&](beast::error_code wec, std::size_t) {
        writing = false;
        if (wec) finish();
      });
    }
    ++seq;
    timer.expires_at(start +
                     std::chrono::nanoseconds(static_cast<std::int64_t>(seq * interval * 1e9)));
    timer.async_wait([&](beast::error_code tec) {
      if (!tec) send_next();
    });
  };
  std::function<void()> read_next = [&] {
    ws.async_read(buffer, [&](beast::error_code rec, std::size_t) {
      if (rec) {
        if (!done)
          std::fprintf(stderr, "tandem perform: connection closed: %s\n", rec.message().c_str());
        done = true;
        timer.cancel();
        stop_signals.cancel();
        return;
      }
      const json msg = json::parse(beast::buffers_to_string(buffer.data()), nullptr, false);
      buffer.consume(buffer.size());
      const std::string type = msg.is_discarded() ? "" : StringOr(msg, "type", "");
      if (type == "ack") {
        const auto seq_it = msg.find("seq");
        const bool has_seq = seq_it != msg.end() && seq_it->is_number_unsigned() &&
                             seq_it->get<std::uint64_t>() <= UINT32_MAX;
        const auto it = has_seq ? sent_at.find(seq_it->get<std::uint32_t>()) : sent_at.end();
        if (it != sent_at.end()) {
          round_trips.push_back(
              std::chrono::duration<double, std::milli>(Clock::now() - it->second).count());
          sent_at.erase(sent_at.begin(), std::next(it));
        }
      } else if (type == "error") {
        std::fprintf(stderr, "tandem perform: server: %s\n", StringOr(msg, "why", "").c_str());
      }
      read_next();
    });
  };
  stop_signals.async_wait([&](beast::error_code sec, int) {
    if (!sec) finish();
  });
  send_next();
  read_next();
  ioc.run();

  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  const json report{{"frames_sent", seq},
                    {"seconds", wall},
                    {"acks", round_trips.size()},
                    {"round_trip_ms_p50", Percentile(round_trips, 0.5)},
                    {"round_trip_ms_p99", Percentile(round_trips, 0.99)},
                    {"round_trip_ms_max", Percentile(round_trips, 1.0)}};
  if (args.json) {
    std::printf("%s\n", report.dump(2).c_str());
  } else {
    std::printf(
        "streamed %u frames to %s in %.1f s; round trip p50 %.2f ms, p99 %.2f ms (%zu acks)\n", seq,
        args.character.c_str(), wall, report["round_trip_ms_p50"].get<double>(),
        report["round_trip_ms_p99"].get<double>(), round_trips.size());
  }
  return 0;
}

}  // namespace

CommandRunner AddPerformCommand(CLI::App& app) {
  auto args = std::make_shared<PerformArgs>();
  CLI::App* cmd = app.add_subcommand("perform", "Stream a capture to a server as a live performer");
  cmd->add_option("clip", args->clip, "BVH capture to stream")->required();
  cmd->add_option("--server", args->server, "ws://HOST:PORT/perform");
  cmd->add_option("--character", args->character, "Character of the scene to drive")->required();
  cmd->add_flag("--loop", args->loop, "Start over at the end");
  cmd->add_option("--speed", args->speed, "Playback speed factor")->check(CLI::Range(0.01, 100.0));
  cmd->add_option("--scale", args->scale, "Metres per file unit (overrides unit detection)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--duration", args->duration, "Stop after this many seconds")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", args->json, "Print the latency report as JSON");
  return [args] { return Perform(*args); };
}

}  // namespace tandem::apps
