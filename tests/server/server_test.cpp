// The server over real sockets: a Beast client against a server on an ephemeral loopback port,
// through the protocol and every robustness case of issue 4. Each fault must give one log line,
// close only the offending connection and leave the simulation running.
#include "tandem/server/server.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "tandem/server/protocol.h"
#include "test_scene.h"
#include "ws_client.h"

namespace tandem::server {
namespace {

using namespace std::chrono_literals;
using testing::WsClient;
using json = nlohmann::json;

class ServerTest : public ::testing::Test {
 protected:
  void StartServer(int characters = 1, std::function<void(ServerSpec&)> tweak = {}) {
    ServerSpec spec{.simulation = testing::WalkSpec(characters), .port = 0};
    spec.idle_timeout = 1.0;
    spec.handshake_timeout = 0.5;
    spec.max_message_bytes = 64 * 1024;
    spec.log = [this](std::string_view line) {
      std::lock_guard lock(log_mutex_);
      log_.emplace_back(line);
    };
    if (tweak) tweak(spec);
    auto server = Server::Start(std::move(spec));
    ASSERT_TRUE(server) << server.error().message();
    server_.emplace(std::move(*server));
  }

  int port() const { return server_->port(); }

  // lines of the log containing `needle`
  int LogCount(const std::string& needle) {
    std::lock_guard lock(log_mutex_);
    return static_cast<int>(std::count_if(log_.begin(), log_.end(), [&](const std::string& l) {
      return l.find(needle) != std::string::npos;
    }));
  }
  std::string Log() {
    std::lock_guard lock(log_mutex_);
    std::string all;
    for (const auto& l : log_) all += l + "\n";
    return all;
  }

  // a viewer past its hello, with the welcome and scene read
  void JoinViewer(WsClient& viewer) {
    ASSERT_TRUE(viewer.Connect(port(), "/view"));
    ASSERT_TRUE(viewer.SendText(R"({"type":"hello","protocol":1,"client":"test"})"));
    ASSERT_TRUE(viewer.ReadUntil("\"welcome\""));
    ASSERT_TRUE(viewer.ReadUntil("\"scene\""));
  }

  json NextState(WsClient& viewer) {
    auto m = viewer.ReadUntil("\"state\"");
    if (!m) return {};
    return json::parse(*m);
  }

  void JoinPerformer(WsClient& p, const std::string& character = "actor") {
    ASSERT_TRUE(p.Connect(port(), "/perform"));
    ASSERT_TRUE(
        p.SendText(json{{"type", "hello"}, {"protocol", 1}, {"character", character}}.dump()));
    auto w = p.ReadUntil("\"welcome\"");
    ASSERT_TRUE(w) << Log();
    EXPECT_EQ(json::parse(*w)["joints"].get<int>(), testing::WalkClip().num_joints());
  }

  PoseFrame ClipFrame(int f, std::uint32_t seq) {
    const anim::Motion& clip = testing::WalkClip();
    f %= clip.num_frames;
    PoseFrame frame{.seq = seq, .root = clip.translation_frames()(f, 0)};
    for (int j = 0; j < clip.num_joints(); ++j)
      frame.rotations.push_back(clip.rotation_frames()(f, j));
    return frame;
  }

  // a fault case: the message gets an error back, the connection is closed, one log line
  void ExpectFault(const std::string& path, const std::string& hello, const std::string& message,
                   bool binary, const std::string& log_needle) {
    const int before = LogCount(log_needle);
    WsClient c;
    ASSERT_TRUE(c.Connect(port(), path));
    if (!hello.empty()) {
      ASSERT_TRUE(c.SendText(hello));
      ASSERT_TRUE(c.ReadUntil("\"welcome\"")) << Log();
    }
    if (binary) {
      c.SendBinary(message);
    } else {
      c.SendText(message);
    }
    auto error = c.ReadUntil("\"error\"", 2000ms);
    EXPECT_TRUE(error) << "no error message for " << log_needle;
    // then the server closes
    for (int i = 0; i < 100 && c.Read(2000ms); ++i) {
    }
    EXPECT_TRUE(c.closed()) << c.error().message();
    EXPECT_EQ(LogCount(log_needle), before + 1) << Log();
  }

  std::mutex log_mutex_;
  std::vector<std::string> log_;
  std::optional<Server> server_;  // last: stopped before the log it writes to goes
};

const std::string kPerformHello = R"({"type":"hello","protocol":1,"character":"actor"})";
const std::string kControlHello = R"({"type":"hello","protocol":1})";

TEST_F(ServerTest, PortInUseIsAClearError) {
  StartServer();
  ServerSpec spec{.simulation = testing::WalkSpec(1), .port = port()};
  auto second = Server::Start(std::move(spec));
  ASSERT_FALSE(second);
  EXPECT_NE(second.error().message().find("in use"), std::string::npos) << second.error().message();
  EXPECT_NE(second.error().message().find(std::to_string(port())), std::string::npos);
}

TEST_F(ServerTest, ServesViewerFilesAndNothingOutsideThem) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("tandem_viewer_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "index.html") << "<html>tandem viewer</html>";
  StartServer(1, [&](ServerSpec& s) { s.viewer_dir = dir; });
  namespace beast = boost::beast;
  auto get = [&](const std::string& target) {
    boost::asio::io_context ioc;
    beast::tcp_stream stream(ioc);
    stream.expires_after(3s);
    stream.connect(boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"),
                                                  static_cast<unsigned short>(port())));
    beast::http::request<beast::http::empty_body> req(beast::http::verb::get, target, 11);
    req.set(beast::http::field::host, "127.0.0.1");
    beast::http::write(stream, req);
    beast::flat_buffer buffer;
    beast::http::response<beast::http::string_body> res;
    beast::http::read(stream, buffer, res);
    return res;
  };
  const auto index = get("/");
  EXPECT_EQ(index.result_int(), 200);
  EXPECT_NE(index.body().find("tandem viewer"), std::string::npos);
  EXPECT_EQ(get("/../../etc/passwd").result_int(), 404);
  EXPECT_EQ(get("/missing.js").result_int(), 404);
  std::filesystem::remove_all(dir);
}

TEST_F(ServerTest, ViewerReceivesStateAtAboutSixtyHertz) {
  StartServer(2);
  WsClient viewer;
  JoinViewer(viewer);
  const json first = NextState(viewer);
  ASSERT_FALSE(first.is_null());
  ASSERT_EQ(first["characters"].size(), 2u);
  const auto start = std::chrono::steady_clock::now();
  int n = 0;
  json last;
  while (std::chrono::steady_clock::now() - start < 500ms) {
    last = NextState(viewer);
    ASSERT_FALSE(last.is_null());
    ++n;
  }
  EXPECT_GE(n, 20);  // 30 expected in half a second
  EXPECT_LE(n, 40);
  EXPECT_GT(last["time"].get<double>(), first["time"].get<double>());
  EXPECT_EQ(last["characters"][0]["bodies"].size() % 7, 0u);
}

TEST_F(ServerTest, PerformerDrivesItsCharacterDropoutHoldsReconnectResumes) {
  StartServer(2);
  WsClient viewer;
  JoinViewer(viewer);
  {
    WsClient p;
    JoinPerformer(p, "other");
    for (std::uint32_t s = 1; s <= 10; ++s) {
      ASSERT_TRUE(p.SendBinary(EncodePoseFrame(ClipFrame(30 + s, s))));
      std::this_thread::sleep_for(5ms);
    }
    auto ack = p.ReadUntil("\"seq\":10");
    ASSERT_TRUE(ack) << Log();
    // the viewers see the live character
    bool seen = false;
    for (int i = 0; i < 30 && !seen; ++i) {
      const json s = NextState(viewer);
      seen = s["characters"][1]["live"].get<bool>() && s["characters"][1]["performer_seq"] == 10;
      EXPECT_FALSE(s["characters"][0]["live"].get<bool>());
    }
    EXPECT_TRUE(seen);
    p.Close();
  }
  // dropout: not live any more, the target holds
  bool released = false;
  for (int i = 0; i < 60 && !released; ++i)
    released = !NextState(viewer)["characters"][1]["live"].get<bool>();
  EXPECT_TRUE(released);
  EXPECT_EQ(LogCount("holds its last pose"), 1) << Log();
  // reconnect: frames flow again
  WsClient again;
  JoinPerformer(again, "other");
  // the JSON form this time
  const PoseFrame f = ClipFrame(50, 11);
  json rotations = json::array();
  for (const Quat& q : f.rotations) rotations.push_back({q.w(), q.x(), q.y(), q.z()});
  ASSERT_TRUE(again.SendText(json{
      {"type", "pose"},
      {"seq", 11},
      {"root", {f.root.x(), f.root.y(), f.root.z()}},
      {"rotations", rotations}}.dump()));
  EXPECT_TRUE(again.ReadUntil("\"seq\":11")) << Log();
}

// Issue 4's acceptance: two performers drive two characters in one world and the characters
// collide. The scene puts the second character 1 m beside the first; both performers stream the
// same walking frame, the second's root 0.15 m beside the first's, so the targets' trunks overlap
// and the characters must push each other: the viewers are told of a contact between the
// characters, and from then on their trunks stay further apart than the targets' (they lean on
// each other, loose as their support rule makes them, but do not pass through each other).
TEST_F(ServerTest, TwoPerformersDriveTwoCharactersThatCollide) {
  StartServer(2, [](ServerSpec& spec) {
    auto other = control::PrepareCharacter("other", testing::WalkClip(), {}, 0, Vec3(1.0, 0, 0));
    ASSERT_TRUE(other);
    spec.simulation.characters[1] = std::move(*other);
    spec.idle_timeout = 10;  // the viewer only listens for longer than the usual 1 s
  });
  std::vector<int> trunk;
  {
    auto setup = control::PrepareCharacter("probe", testing::WalkClip());
    ASSERT_TRUE(setup);
    for (anim::Segment s :
         {anim::Segment::kPelvis, anim::Segment::kAbdomen, anim::Segment::kThorax}) {
      trunk.push_back(setup->body.segment_to_body[static_cast<int>(s)]);
    }
  }
  WsClient viewer;
  JoinViewer(viewer);
  WsClient a, b;
  JoinPerformer(a, "actor");
  JoinPerformer(b, "other");
  const Vec3 beside(0.15, 0, 0);
  // the trunk's bodies, closest horizontally
  const auto trunk_gap = [&](const json& state, const char* key) {
    double gap = 1e9;
    for (int b : trunk) {
      const json& p0 = state["characters"][0][key];
      const json& p1 = state["characters"][1][key];
      gap = std::min(gap, std::hypot(p1[7 * b].get<double>() - p0[7 * b].get<double>(),
                                     p1[7 * b + 1].get<double>() - p0[7 * b + 1].get<double>()));
    }
    return gap;
  };
  double closest = 1e9, gap_sum = 0, target_gap = 0;
  int after_contact = 0;
  bool contact = false;
  json last;
  // frames at about 60 Hz for 1.5 s of simulated time (the server publishes as frames come in)
  for (std::uint32_t s = 1; s <= 400 && (last.is_null() || last["time"] < 1.5); ++s) {
    PoseFrame fa = ClipFrame(20, s), fb = ClipFrame(20, s);
    fb.root += beside;
    ASSERT_TRUE(a.SendBinary(EncodePoseFrame(fa)));
    ASSERT_TRUE(b.SendBinary(EncodePoseFrame(fb)));
    std::this_thread::sleep_for(15ms);
    last = NextState(viewer);  // no timed-out reads: they would close the viewer
    ASSERT_TRUE(last.is_object()) << Log();
    for (const json& e : last["events"]) {
      const std::string detail = e["detail"];
      if (e["kind"] == "contact_begin" && (detail.find("touches actor:") != std::string::npos ||
                                           detail.find("touches other:") != std::string::npos)) {
        contact = true;
      }
    }
    if (contact && last["characters"][0].contains("bodies") &&
        last["characters"][1].contains("bodies")) {
      const double gap = trunk_gap(last, "bodies");
      closest = std::min(closest, gap);
      gap_sum += gap;
      target_gap = trunk_gap(last, "target");
      ++after_contact;
    }
  }
  EXPECT_TRUE(contact) << Log();
  ASSERT_TRUE(last.is_object());
  ASSERT_TRUE(last["characters"][0]["live"].get<bool>() && last["characters"][1]["live"]);
  // measured 0.16-0.19 m closest and 0.24-0.26 m on average against the targets' 0.15 m (the
  // bodies' frames, not their geometry: two leaning trunks touch above their frames)
  ASSERT_GT(after_contact, 20);
  EXPECT_NEAR(target_gap, 0.15, 0.01);
  EXPECT_GT(closest, target_gap) << last.dump().substr(0, 2000);
  EXPECT_GT(gap_sum / after_contact, target_gap + 0.05);
}

TEST_F(ServerTest, EachFaultClosesOnlyItsConnection) {
  StartServer();
  WsClient viewer;
  JoinViewer(viewer);
  const double t0 = NextState(viewer)["time"].get<double>();
  const int nj = testing::WalkClip().num_joints();

  ExpectFault("/control", kControlHello, "{\"type\": \"push\", ", false, "malformed JSON");
  ExpectFault("/perform", kPerformHello, EncodePoseFrame(ClipFrame(1, 1)).substr(0, 40), true,
              "size: bad pose frame");
  PoseFrame short_frame = ClipFrame(1, 1);
  short_frame.rotations.resize(nj - 2);
  ExpectFault("/perform", kPerformHello, EncodePoseFrame(short_frame), true, "num_joints");
  PoseFrame nan = ClipFrame(1, 1);
  nan.rotations[3].w() = std::numeric_limits<double>::quiet_NaN();
  ExpectFault("/perform", kPerformHello, EncodePoseFrame(nan), true, "rotations[3]");
  ExpectFault("/perform", "", R"({"type":"hello","protocol":1,"character":"nobody"})", false,
              "unknown character");
  ExpectFault("/view", "", R"({"type":"hello","protocol":7})", false, "unsupported protocol");
  ExpectFault("/control", kControlHello, std::string("\x00\xff\x13garbage\x80", 11), true,
              "binary data");
  ExpectFault("/perform", kPerformHello, std::string(300, '\xee'), true, "magic");
  ExpectFault("/control", kControlHello, R"({"type":"throw","character":"ghost"})", false,
              "no character \"ghost\"");
  ExpectFault("/control", kControlHello, R"({"type":"push","character":"actor","body":"tail"})",
              false, "not a body");
  // a "type" that is not a string threw out of the readers and ended the network thread, and
  // with it the process (found by fuzz/protocol_fuzz.cpp)
  ExpectFault("/perform", kPerformHello, R"({"type":0.5,"root":[0,0,1]})", false,
              "type: bad pose frame");
  ExpectFault("/view", "", R"({"type":1,"protocol":1})", false, "type: bad hello");
  ExpectFault("/perform", kPerformHello, R"({"type":"pose","seq":-1,"root":[0,0,1]})", false,
              "seq: bad pose frame");

  // over the size limit: Beast refuses it while reading; the server logs it and closes
  {
    const int before = LogCount("-byte limit");
    WsClient big;
    ASSERT_TRUE(big.Connect(port(), "/control"));
    ASSERT_TRUE(big.SendText(kControlHello));
    ASSERT_TRUE(big.ReadUntil("\"welcome\""));
    big.SendText(std::string(200 * 1024, ' '));
    for (int i = 0; i < 10 && big.Read(2000ms); ++i) {
    }
    EXPECT_TRUE(big.closed()) << big.error().message();
    EXPECT_EQ(LogCount("-byte limit"), before + 1) << Log();
  }

  // the viewer was never disturbed and the simulation kept going
  const json later = NextState(viewer);
  ASSERT_FALSE(later.is_null());
  EXPECT_GT(later["time"].get<double>(), t0);
  EXPECT_EQ(server_->stats().viewers, 1);
  EXPECT_GE(server_->stats().faults, 14);
}

TEST_F(ServerTest, IdleAndHalfOpenConnectionsAreDropped) {
  StartServer();
  // a TCP connection that never sends a request
  boost::asio::io_context ioc;
  boost::asio::ip::tcp::socket raw(ioc);
  raw.connect({boost::asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port())});
  // a WebSocket that never says hello
  WsClient silent;
  ASSERT_TRUE(silent.Connect(port(), "/view"));
  // a viewer that joins, then stops reading (so never answers pings): half-open to the server
  WsClient half;
  JoinViewer(half);
  // each is dropped after its timeout (0.5 s, 0.5 s, 1 s); a loaded machine may be late
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < end &&
         (LogCount("idle connection") < 1 || LogCount("no hello") < 1 ||
          LogCount("idle or half-open") < 1 || server_->stats().viewers > 0)) {
    std::this_thread::sleep_for(50ms);
  }
  std::this_thread::sleep_for(200ms);  // and nothing more is logged for them
  EXPECT_EQ(LogCount("idle connection"), 1) << Log();
  EXPECT_EQ(LogCount("no hello"), 1) << Log();
  EXPECT_EQ(LogCount("idle or half-open"), 1) << Log();
  EXPECT_EQ(server_->stats().viewers, 0);
  char byte;
  boost::system::error_code ec;
  raw.read_some(boost::asio::buffer(&byte, 1), ec);
  EXPECT_TRUE(ec == boost::asio::error::eof || ec == boost::asio::error::connection_reset)
      << ec.message();
}

TEST_F(ServerTest, TwoHundredConnectDisconnectCycles) {
  StartServer();
  for (int i = 0; i < 200; ++i) {
    WsClient c;
    ASSERT_TRUE(c.Connect(port(), i % 2 ? "/view" : "/perform")) << i;
    ASSERT_TRUE(c.SendText(i % 2 ? kControlHello : kPerformHello));
    ASSERT_TRUE(c.ReadUntil("\"welcome\"")) << i << Log();
    if (i % 3 == 0) {
      c.Abort();  // no close handshake
    } else {
      c.Close();
    }
  }
  std::this_thread::sleep_for(200ms);
  const ServerStats s = server_->stats();
  EXPECT_EQ(s.viewers, 0);
  EXPECT_EQ(s.performers, 0);
  EXPECT_EQ(s.faults, 0) << Log();
  WsClient viewer;
  JoinViewer(viewer);
  EXPECT_FALSE(NextState(viewer).is_null());
}

TEST_F(ServerTest, ControlPauseStepThrowResetAndSet) {
  StartServer();
  WsClient viewer;
  JoinViewer(viewer);
  WsClient ctl;
  ASSERT_TRUE(ctl.Connect(port(), "/control"));
  ASSERT_TRUE(ctl.SendText(kControlHello));
  ASSERT_TRUE(ctl.ReadUntil("\"welcome\""));
  auto send = [&](const std::string& cmd) {
    ASSERT_TRUE(ctl.SendText(cmd));
    ASSERT_TRUE(ctl.ReadUntil("\"ok\"")) << cmd << Log();
  };
  send(R"({"type":"pause"})");
  std::this_thread::sleep_for(100ms);
  json s = NextState(viewer);
  for (int i = 0; i < 10 && !s["paused"].get<bool>(); ++i) s = NextState(viewer);
  const double paused_at = s["time"].get<double>();
  std::this_thread::sleep_for(100ms);
  EXPECT_DOUBLE_EQ(NextState(viewer)["time"].get<double>(), paused_at);
  send(R"({"type":"step","steps":5})");
  // states queued before the step still show paused_at; the first later one shows the 5 steps
  double stepped = paused_at;
  for (int i = 0; i < 200 && stepped == paused_at; ++i)
    stepped = NextState(viewer)["time"].get<double>();
  EXPECT_NEAR(stepped, paused_at + 0.005, 1e-6);
  std::this_thread::sleep_for(100ms);
  EXPECT_NEAR(NextState(viewer)["time"].get<double>(), paused_at + 0.005, 1e-6);
  send(R"({"type":"resume"})");
  send(R"({"type":"set","character":"actor","alpha":0.8})");
  send(R"({"type":"throw","character":"actor","body":"head"})");
  EXPECT_TRUE(viewer.ReadUntil("\"kind\":\"throw\"")) << Log();
  send(R"({"type":"push","character":"actor","body":"thorax","force":[0,200,0]})");
  EXPECT_TRUE(viewer.ReadUntil("\"kind\":\"push\""));
  send(R"({"type":"reset"})");
  EXPECT_TRUE(viewer.ReadUntil("\"kind\":\"reset\""));
}

TEST_F(ServerTest, SlowViewerQueueDropsOldest) {
  StartServer(2, [](ServerSpec& s) {
    s.publish_rate = 1000;
    s.idle_timeout = 30;
  });
  WsClient slow;
  JoinViewer(slow);
  WsClient fast;
  JoinViewer(fast);
  // slow stops reading; the socket buffers fill, then its queue drops the oldest states
  const auto end = std::chrono::steady_clock::now() + 3s;
  while (server_->stats().dropped_messages == 0 && std::chrono::steady_clock::now() < end) {
    ASSERT_TRUE(fast.Read());
  }
  EXPECT_GT(server_->stats().dropped_messages, 0);
  EXPECT_FALSE(NextState(fast).is_null());
}

}  // namespace
}  // namespace tandem::server
