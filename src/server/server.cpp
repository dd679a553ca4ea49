#include "tandem/server/server.h"

#include <fmt/format.h>
#include <pthread.h>
#include <time.h>

#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "tandem/anim/body_model.h"
#include "tandem/io/file.h"
#include "tandem/server/live_world.h"
#include "tandem/server/protocol.h"

namespace tandem::server {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

constexpr std::size_t kMaxConnections = 512;
constexpr std::size_t kMaxHttpBytes = 16 * 1024;  // request line and headers
constexpr std::size_t kReadPiece = 16 * 1024;     // [bytes] read at a time from a WebSocket
constexpr double kMaxLag = 0.05;  // [s] behind the wall clock by more: skip ahead, count misses

std::chrono::nanoseconds Seconds(double s) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(s * 1e9));
}

double ThreadCpuSeconds(pthread_t thread) {
  clockid_t id;
  if (pthread_getcpuclockid(thread, &id) != 0) return 0;
  timespec ts{};
  if (clock_gettime(id, &ts) != 0) return 0;
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string_view MimeType(std::string_view path) {
  const auto ends = [&](std::string_view e) { return path.ends_with(e); };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js") || ends(".mjs")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".json")) return "application/json";
  if (ends(".png")) return "image/png";
  if (ends(".svg")) return "image/svg+xml";
  return "application/octet-stream";
}

}  // namespace

class Session;

struct Server::Impl {
  ServerSpec spec;
  std::optional<LiveWorld> live;  // the simulation thread's alone after Start

  // read-only after Start: what the network thread checks messages against
  std::vector<std::string> names;                     // (ncharacters)
  std::vector<int> joints;                            // (ncharacters)
  std::vector<std::vector<std::string>> joint_names;  // (ncharacters x njoints)
  std::vector<std::set<std::string>> body_names;      // (ncharacters)
  std::string scene_json;

  // optional: Stop destroys them first, while the sessions' handlers can still see the rest
  std::optional<net::io_context> ioc{std::in_place, 1};
  std::optional<tcp::acceptor> acceptor{std::in_place, *ioc};
  bool dead = false;  // set once the network thread is gone: sessions unregister nowhere
  int port = 0;
  std::thread net_thread, sim_thread;
  std::atomic<bool> stopping{false};
  std::once_flag stop_once;

  // network thread only
  std::uint64_t next_id = 1;
  std::map<std::uint64_t, std::weak_ptr<Session>> sessions;
  std::map<std::uint64_t, std::weak_ptr<Session>> viewers;
  std::vector<std::weak_ptr<Session>> performers;  // (ncharacters)

  // the inbox: network thread -> simulation thread
  struct InFrame {
    int character;
    PoseFrame frame;
    double rate;
  };
  std::mutex inbox_mutex;
  std::condition_variable inbox_ready;  // wakes the simulation thread between steps
  std::deque<InFrame> frames;
  std::deque<Command> commands;
  std::vector<int> releases;

  // statistics, written by either thread
  std::atomic<std::int64_t> steps{0}, missed{0}, publishes{0}, dropped_messages{0},
      dropped_inbox{0}, faults{0};
  std::atomic<int> n_performers{0}, n_viewers{0}, n_controllers{0};
  std::atomic<double> sim_time{0}, rtf{0};
  Clock::time_point started = Clock::now();

  void Log(std::string_view line) const {
    if (spec.log) {
      spec.log(line);
    } else {
      std::fprintf(stderr, "tandem serve: %.*s\n", static_cast<int>(line.size()), line.data());
    }
  }

  void Accept();
  void SimLoop();
  void Broadcast(std::shared_ptr<const std::string> message);
  void Ack(std::vector<std::pair<int, std::int64_t>> acks, double time);
  void CloseAll();

  void PushFrame(int character, PoseFrame frame, double rate) {
    std::lock_guard lock(inbox_mutex);
    if (frames.size() >= spec.inbox_limit) {
      frames.pop_front();
      ++dropped_inbox;
    }
    frames.push_back({character, std::move(frame), rate});
    inbox_ready.notify_one();
  }
  void PushCommand(Command command) {
    std::lock_guard lock(inbox_mutex);
    if (commands.size() >= spec.inbox_limit) {
      commands.pop_front();
      ++dropped_inbox;
    }
    commands.push_back(std::move(command));
    inbox_ready.notify_one();
  }
  void PushRelease(int character) {
    std::lock_guard lock(inbox_mutex);
    releases.push_back(character);
  }
};

// One connection: an HTTP request (a file, or the upgrade), then, if upgraded, a WebSocket peer
// of one role. Lives on the network thread only.
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(Server::Impl* impl, tcp::socket socket, std::uint64_t id)
      : impl_(impl), http_(std::move(socket)), id_(id), hello_timer_(*impl->ioc) {
    boost::system::error_code ec;
    // small messages go out at once: Nagle's algorithm with delayed acks holds them ~40 ms
    beast::get_lowest_layer(http_).socket().set_option(tcp::no_delay(true), ec);
    const auto ep = beast::get_lowest_layer(http_).socket().remote_endpoint(ec);
    remote_ = ec ? "?" : fmt::format("{}:{}", ep.address().to_string(), ep.port());
  }

  void Start() { ReadRequest(); }

  // Sends a message (copied once, shared among receivers); the oldest waiting one is dropped
  // when the queue is full.
  void Send(std::shared_ptr<const std::string> message, bool binary = false) {
    if (!ws_ || closing_) return;
    const std::size_t in_flight = writing_ ? 1 : 0;
    if (queue_.size() >= impl_->spec.send_queue_limit + in_flight) {
      queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(in_flight));
      ++impl_->dropped_messages;
    }
    queue_.push_back({std::move(message), binary});
    if (!writing_) Write();
  }
  void Send(std::string message) { Send(std::make_shared<const std::string>(std::move(message))); }

  // Closes gracefully after what is queued (a fault's error message, a shutdown).
  void Close(websocket::close_code code) {
    if (!ws_) {
      boost::system::error_code ec;
      beast::get_lowest_layer(http_).socket().shutdown(tcp::socket::shutdown_both, ec);
      beast::get_lowest_layer(http_).close();
      return;
    }
    if (closing_) return;
    closing_ = true;
    close_code_ = code;
    if (!writing_) DoClose();
  }

  // One log line, the error to the peer, then close: the rest of the server carries on.
  void Fault(const Error& error, websocket::close_code code = websocket::close_code::policy_error) {
    if (closing_) return;
    ++impl_->faults;
    impl_->Log(
        fmt::format("fault: {} /{} #{}: {}", remote_, RoleName(role_), id_, error.message()));
    Send(ErrorJson(error));
    Close(code);
  }

  int character() const { return character_; }

  ~Session() { Gone(); }

 private:
  struct Out {
    std::shared_ptr<const std::string> message;
    bool binary = false;
  };

  void ReadRequest() {
    http_.expires_after(Seconds(impl_->spec.handshake_timeout));
    parser_.emplace();
    parser_->header_limit(kMaxHttpBytes);
    parser_->body_limit(kMaxHttpBytes);
    http::async_read(
        http_, buffer_, *parser_,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->OnRequest(ec); });
  }

  void OnRequest(beast::error_code ec) {
    if (ec == http::error::end_of_stream || ec == net::error::operation_aborted ||
        ec == net::error::eof || ec == net::error::connection_reset) {
      return;  // the peer went away between requests
    }
    if (ec == beast::error::timeout) {
      if (requests_ == 0) {
        ++impl_->faults;
        impl_->Log(fmt::format("fault: {} #{}: idle connection: no HTTP request within {} s",
                               remote_, id_, impl_->spec.handshake_timeout));
      }
      return;
    }
    if (ec) {
      ++impl_->faults;
      impl_->Log(fmt::format("fault: {} #{}: bad HTTP request: {}", remote_, id_, ec.message()));
      return;
    }
    ++requests_;
    http::request<http::string_body> req = parser_->release();
    if (websocket::is_upgrade(req)) {
      const auto role = RoleFromPath(std::string_view(req.target().data(), req.target().size()));
      if (!role) {
        Respond(req, http::status::not_found, "no such endpoint (/perform, /view, /control)\n",
                "text/plain");
        return;
      }
      Upgrade(*role, std::move(req));
      return;
    }
    ServeFile(req);
  }

  void ServeFile(const http::request<http::string_body>& req) {
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      Respond(req, http::status::method_not_allowed, "GET only\n", "text/plain");
      return;
    }
    std::string path(req.target().data(), req.target().size());
    if (const auto q = path.find('?'); q != std::string::npos) path.resize(q);
    if (path == "/") path = "/index.html";
    const bool safe = path.find("..") == std::string::npos &&
                      path.find_first_not_of(
                          "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                          "0123456789._-/") == std::string::npos;
    if (!safe || impl_->spec.viewer_dir.empty()) {
      Respond(req, http::status::not_found, "not found\n", "text/plain");
      return;
    }
    auto body = io::ReadFile(impl_->spec.viewer_dir / path.substr(1), 64 << 20);
    if (!body) {
      Respond(req, http::status::not_found, "not found\n", "text/plain");
      return;
    }
    Respond(req, http::status::ok, std::move(*body), MimeType(path));
  }

  void Respond(const http::request<http::string_body>& req, http::status status, std::string body,
               std::string_view type) {
    auto res = std::make_shared<http::response<http::string_body>>(status, req.version());
    res->set(http::field::server, "tandem");
    res->set(http::field::content_type, std::string(type));
    res->set(http::field::cache_control, "no-cache");
    res->keep_alive(req.keep_alive());
    if (req.method() != http::verb::head) res->body() = std::move(body);
    res->prepare_payload();
    http::async_write(http_, *res,
                      [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
                        if (ec || !res->keep_alive()) {
                          beast::error_code ignored;
                          beast::get_lowest_layer(self->http_)
                              .socket()
                              .shutdown(tcp::socket::shutdown_send, ignored);
                          return;
                        }
                        self->ReadRequest();
                      });
  }

  void Upgrade(Role role, http::request<http::string_body> req) {
    role_ = role;
    http_.expires_never();
    ws_.emplace(std::move(http_));
    websocket::stream_base::timeout timeout{};
    timeout.handshake_timeout = Seconds(impl_->spec.handshake_timeout);
    timeout.idle_timeout = Seconds(impl_->spec.idle_timeout);
    timeout.keep_alive_pings = true;  // a half-open peer never answers: dropped after idle
    ws_->set_option(timeout);
    ws_->read_message_max(impl_->spec.max_message_bytes + 4 * kReadPiece);  // a backstop only
    ws_->set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "tandem"); }));
    ws_->async_accept(req, [self = shared_from_this()](beast::error_code ec) {
      if (ec) {
        ++self->impl_->faults;
        self->impl_->Log(fmt::format("fault: {} /{} #{}: WebSocket handshake failed: {}",
                                     self->remote_, RoleName(self->role_), self->id_,
                                     ec.message()));
        return;
      }
      // the hello must come soon
      self->hello_timer_.expires_after(Seconds(self->impl_->spec.handshake_timeout));
      self->hello_timer_.async_wait([weak = self->weak_from_this()](beast::error_code ec) {
        auto s = weak.lock();
        if (ec || !s || s->hello_done_) return;
        s->Fault(Error{"no hello", "connection",
                       fmt::format("nothing received within {} s of connecting",
                                   s->impl_->spec.handshake_timeout)});
      });
      self->Read();
    });
  }

  void Read() {
    // in pieces, so an oversize message is refused here (with a reason for the peer) before it
    // is all in memory
    ws_->async_read_some(
        buffer_, kReadPiece,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->OnRead(ec); });
  }

  void OnRead(beast::error_code ec) {
    if (ec) {
      hello_timer_.cancel();
      // Beast closes an oversize message itself (code 1009) and then reports `closed`
      const bool too_big = ec == websocket::error::message_too_big ||
                           (ec == websocket::error::closed && !closing_ &&
                            ws_->reason().code == websocket::close_code::too_big);
      if (closing_) {
        // a fault already said why; the peer not answering our close is no second fault
      } else if (too_big) {
        ++impl_->faults;
        impl_->Log(fmt::format("fault: {} /{} #{}: message over the {}-byte limit", remote_,
                               RoleName(role_), id_, impl_->spec.max_message_bytes));
      } else if (ec == beast::error::timeout) {
        ++impl_->faults;
        impl_->Log(fmt::format("fault: {} /{} #{}: no traffic for {} s (idle or half-open)",
                               remote_, RoleName(role_), id_, impl_->spec.idle_timeout));
      } else if (ec != websocket::error::closed && ec != net::error::operation_aborted) {
        impl_->Log(fmt::format("{} /{} #{}: connection lost: {}", remote_, RoleName(role_), id_,
                               ec.message()));
      }
      Gone();
      return;
    }
    if (buffer_.size() > impl_->spec.max_message_bytes) {
      Fault(Error{"message too big", "message",
                  fmt::format("over the {}-byte limit", impl_->spec.max_message_bytes)},
            websocket::close_code::too_big);
      return;
    }
    if (!ws_->is_message_done()) {
      Read();
      return;
    }
    const auto data = buffer_.cdata();
    const std::span<const std::byte> bytes(static_cast<const std::byte*>(data.data()), data.size());
    const std::string_view text(static_cast<const char*>(data.data()), data.size());
    Handle(ws_->got_binary(), bytes, text);
    buffer_.consume(buffer_.size());
    if (!closing_) Read();
  }

  void Handle(bool binary, std::span<const std::byte> bytes, std::string_view text) {
    if (!hello_done_) {
      if (binary) {
        Fault(Error{"bad hello", "message", "binary data before the hello"},
              websocket::close_code::bad_payload);
        return;
      }
      auto hello = ParseHello(text, role_);
      if (!hello) {
        Fault(hello.error(), websocket::close_code::bad_payload);
        return;
      }
      Welcome(*hello);
      return;
    }
    switch (role_) {
      case Role::kPerform: {
        const int nj = impl_->joints[character_];
        auto frame = binary ? DecodePoseFrame(bytes, nj) : ParsePoseJson(text, nj);
        if (!frame) {
          Fault(frame.error(), websocket::close_code::bad_payload);
          return;
        }
        impl_->PushFrame(character_, std::move(*frame), rate_);
        return;
      }
      case Role::kControl: {
        if (binary) {
          Fault(Error{"bad control command", "message", "binary data (commands are JSON text)"},
                websocket::close_code::bad_payload);
          return;
        }
        auto command = ParseCommand(text);
        if (!command) {
          Fault(command.error(), websocket::close_code::bad_payload);
          return;
        }
        if (const auto* ping = std::get_if<PingCommand>(&*command)) {
          Send(fmt::format(R"({{"type":"pong","id":{}}})", ping->id));
          return;
        }
        if (auto st = CheckNames(*command); !st) {
          Fault(st.error(), websocket::close_code::bad_payload);
          return;
        }
        impl_->PushCommand(std::move(*command));
        Send(R"({"type":"ok"})");
        return;
      }
      case Role::kView: {
        // viewers only listen; a text ping is tolerated, anything else is a fault
        if (binary || text.find("\"ping\"") == std::string_view::npos) {
          Fault(Error{"unexpected message", "message", "a viewer sends only its hello"},
                websocket::close_code::bad_payload);
        }
        return;
      }
    }
  }

  // unknown characters and bodies are the sender's fault, found here rather than in the loop
  Status CheckNames(const Command& command) const {
    auto check = [&](const std::string& character, const std::string* body) -> Status {
      const auto it = std::find(impl_->names.begin(), impl_->names.end(), character);
      if (it == impl_->names.end()) {
        return Error{"bad control command", "character",
                     fmt::format("no character \"{}\" (the scene has: {})", character,
                                 fmt::join(impl_->names, ", "))};
      }
      const auto& bodies = impl_->body_names[it - impl_->names.begin()];
      if (body && !bodies.contains(*body)) {
        return Error{"bad control command", "body",
                     fmt::format("\"{}\" is not a body of {} (bodies: {})", *body, character,
                                 fmt::join(bodies, ", "))};
      }
      return {};
    };
    if (const auto* t = std::get_if<ThrowCommand>(&command)) return check(t->character, &t->body);
    if (const auto* p = std::get_if<PushCommand>(&command)) return check(p->character, &p->body);
    if (const auto* s = std::get_if<SetCommand>(&command)) return check(s->character, nullptr);
    return {};
  }

  void Welcome(const Hello& hello) {
    json w{{"type", "welcome"},
           {"protocol", kProtocolVersion},
           {"server", "tandem 0.1.0"},
           {"role", RoleName(role_)},
           {"characters", impl_->names}};
    if (role_ == Role::kPerform) {
      const auto it = std::find(impl_->names.begin(), impl_->names.end(), hello.character);
      if (it == impl_->names.end()) {
        Fault(Error{"unknown character", "character",
                    fmt::format("no character \"{}\" (the scene has: {})", hello.character,
                                fmt::join(impl_->names, ", "))});
        return;
      }
      character_ = static_cast<int>(it - impl_->names.begin());
      rate_ = hello.rate;
      w["character"] = hello.character;
      w["joints"] = impl_->joints[character_];
      w["joint_names"] = impl_->joint_names[character_];
      // the newest performer of a character wins: a reconnect replaces a half-open old one
      if (auto old = impl_->performers[character_].lock(); old && old.get() != this) {
        impl_->Log(
            fmt::format("performer #{} of {} replaced by #{}", old->id_, hello.character, id_));
        old->character_ = -1;
        old->Close(websocket::close_code::going_away);
        --impl_->n_performers;
      }
      impl_->performers[character_] = weak_from_this();
      ++impl_->n_performers;
    } else if (role_ == Role::kView) {
      impl_->viewers[id_] = weak_from_this();
      ++impl_->n_viewers;
    } else {
      ++impl_->n_controllers;
    }
    hello_done_ = true;
    hello_timer_.cancel();
    impl_->Log(fmt::format("{} /{} #{} joined{}{}", remote_, RoleName(role_), id_,
                           hello.character.empty() ? "" : " as ", hello.character));
    Send(w.dump());
    if (role_ == Role::kView) Send(std::make_shared<const std::string>(impl_->scene_json));
  }

  void Write() {
    writing_ = true;
    ws_->text(!queue_.front().binary);
    ws_->async_write(net::buffer(*queue_.front().message),
                     [self = shared_from_this()](beast::error_code ec, std::size_t) {
                       self->writing_ = false;
                       if (ec) {
                         self->queue_.clear();
                         return;  // the read side reports the loss
                       }
                       self->queue_.pop_front();
                       if (!self->queue_.empty()) {
                         self->Write();
                       } else if (self->closing_) {
                         self->DoClose();
                       }
                     });
  }

  void DoClose() {
    if (close_sent_) return;
    close_sent_ = true;
    ws_->async_close(close_code_, [self = shared_from_this()](beast::error_code) { self->Gone(); });
  }

  // unregisters once; a performer's character then holds its last pose
  void Gone() {
    if (gone_ || impl_->dead) return;
    gone_ = true;
    impl_->sessions.erase(id_);
    if (!hello_done_) return;
    switch (role_) {
      case Role::kPerform:
        if (character_ >= 0 && impl_->performers[character_].lock().get() == this) {
          impl_->performers[character_].reset();
          --impl_->n_performers;
          impl_->PushRelease(character_);
          impl_->Log(fmt::format("{} /perform #{} left; {} holds its last pose", remote_, id_,
                                 impl_->names[character_]));
        } else if (character_ >= 0 && impl_->performers[character_].expired()) {
          // destroyed while registered (the weak pointer is already dead)
          impl_->performers[character_].reset();
          --impl_->n_performers;
          impl_->PushRelease(character_);
        }
        break;
      case Role::kView:
        impl_->viewers.erase(id_);
        --impl_->n_viewers;
        break;
      case Role::kControl:
        --impl_->n_controllers;
        break;
    }
  }

  Server::Impl* impl_;  // outlives every session (Stop)
  beast::tcp_stream http_;
  std::optional<websocket::stream<beast::tcp_stream>> ws_;
  std::optional<http::request_parser<http::string_body>> parser_;
  beast::flat_buffer buffer_;
  std::uint64_t id_;
  std::string remote_;
  Role role_ = Role::kView;
  net::steady_timer hello_timer_;
  bool hello_done_ = false;
  int character_ = -1;
  double rate_ = 60;
  int requests_ = 0;
  std::deque<Out> queue_;
  bool writing_ = false;
  bool closing_ = false;
  bool close_sent_ = false;
  bool gone_ = false;
  websocket::close_code close_code_ = websocket::close_code::normal;
};

void Server::Impl::Accept() {
  acceptor->async_accept([self = this](beast::error_code ec, tcp::socket socket) {
    if (ec) {
      if (ec != net::error::operation_aborted) {
        self->Log(fmt::format("accept failed: {}", ec.message()));
      }
      if (!self->stopping && self->acceptor->is_open()) self->Accept();
      return;
    }
    if (self->sessions.size() >= kMaxConnections) {
      ++self->faults;
      self->Log(fmt::format("fault: refused a connection: {} open (the limit)", kMaxConnections));
      boost::system::error_code ignored;
      socket.close(ignored);
    } else {
      const std::uint64_t id = self->next_id++;
      auto session = std::make_shared<Session>(self, std::move(socket), id);
      self->sessions[id] = session;
      session->Start();
    }
    self->Accept();
  });
}

void Server::Impl::Broadcast(std::shared_ptr<const std::string> message) {
  net::post(*ioc, [self = this, message = std::move(message)] {
    for (auto& [id, weak] : self->viewers) {
      if (auto s = weak.lock()) s->Send(message);
    }
  });
}

void Server::Impl::Ack(std::vector<std::pair<int, std::int64_t>> acks, double time) {
  net::post(*ioc, [self = this, acks = std::move(acks), time] {
    for (const auto& [c, seq] : acks) {
      if (auto s = self->performers[c].lock()) {
        s->Send(fmt::format(R"({{"type":"ack","seq":{},"time":{:.4f}}})", seq, time));
      }
    }
  });
}

void Server::Impl::CloseAll() {
  boost::system::error_code ignored;
  acceptor->close(ignored);
  for (auto& [id, weak] : std::map(sessions)) {
    if (auto s = weak.lock()) s->Close(websocket::close_code::going_away);
  }
}

void Server::Impl::SimLoop() {
  const double dt = spec.simulation.timestep;
  const auto step = std::chrono::duration_cast<Clock::duration>(Seconds(dt));
  const auto publish_period =
      std::chrono::duration_cast<Clock::duration>(Seconds(1.0 / spec.publish_rate));
  const auto min_interval = Seconds(spec.min_publish_interval);
  bool paused = spec.start_paused;
  int pending_steps = 0;
  std::uint64_t publish_seq = 0;
  Clock::time_point next = Clock::now();  // the next physics step is due
  Clock::time_point next_publish = next;
  Clock::time_point last_publish = next - publish_period;
  // real-time factor over windows of half a second
  Clock::time_point window_start = next;
  double window_sim = live->time();
  bool input_since_publish = false;

  std::deque<InFrame> in_frames;
  std::deque<Command> in_commands;
  std::vector<int> in_releases;
  std::vector<std::pair<int, std::int64_t>> acks;
  while (!stopping) {
    // sense: performer frames, commands and departures; a frame enters the target (and the
    // viewers' state) as soon as it arrives, not at the next step
    {
      std::lock_guard lock(inbox_mutex);
      in_frames.swap(frames);
      in_commands.swap(commands);
      in_releases.swap(releases);
    }
    acks.clear();
    for (const InFrame& f : in_frames) {
      live->SetLivePose(f.character, f.frame, f.rate);
      if (!acks.empty() && acks.back().first == f.character) {
        acks.back().second = f.frame.seq;
      } else {
        acks.emplace_back(f.character, f.frame.seq);
      }
    }
    input_since_publish = input_since_publish || !in_frames.empty();
    in_frames.clear();
    for (int c : in_releases) live->ReleaseLive(c);
    in_releases.clear();
    for (const Command& cmd : in_commands) {
      if (const auto* p = std::get_if<PauseCommand>(&cmd)) {
        paused = p->paused;
      } else if (const auto* s = std::get_if<StepCommand>(&cmd)) {
        pending_steps += s->steps;
      } else if (const auto* steer = std::get_if<SteerCommand>(&cmd)) {
        if (spec.driver) {
          spec.driver->Steer(*steer, *live);
        } else {
          Log("control command refused: steer needs a CIPC scene (tandem serve --cipc)");
        }
      } else if (auto st = live->Apply(cmd); !st) {
        Log(fmt::format("control command refused: {}", st.error().message()));
      } else if (spec.driver && std::holds_alternative<ResetCommand>(cmd)) {
        spec.driver->Reset(*live);
      }
    }
    in_commands.clear();

    // step when due, unless paused; single steps while paused run (and publish) at once
    Clock::time_point now = Clock::now();
    const bool stepped = paused && pending_steps > 0;
    const int n = paused ? std::exchange(pending_steps, 0) : now >= next ? 1 : 0;
    for (int k = 0; k < n; ++k) {
      if (spec.driver) spec.driver->Advance(*live);
      live->Step();
      ++steps;
    }
    sim_time = live->time();
    if (!acks.empty()) Ack(acks, live->time());

    // publish on the 60 Hz grid, or early when a performer frame is in
    now = Clock::now();
    const bool due = now >= next_publish || stepped;
    const bool early =
        spec.publish_on_input && input_since_publish && now - last_publish >= min_interval;
    if (due || early) {
      if (n_viewers > 0) {
        Broadcast(std::make_shared<const std::string>(live->StateJson(rtf, paused, ++publish_seq)));
      }
      ++publishes;
      last_publish = now;
      input_since_publish = false;
      if (due) {
        next_publish += publish_period;
        if (next_publish < now) next_publish = now + publish_period;
      }
    }
    if (now - window_start >= std::chrono::milliseconds(500)) {
      rtf = (live->time() - window_sim) / std::chrono::duration<double>(now - window_start).count();
      window_start = now;
      window_sim = live->time();
    }

    // pace against the wall clock; far behind, skip ahead and count the steps missed
    if (paused) {
      next = now + step;
    } else if (n > 0) {
      next += step;
      if (now - next > Seconds(kMaxLag)) {
        missed += static_cast<std::int64_t>(std::chrono::duration<double>(now - next).count() / dt);
        next = now;
      }
    }
    // sleep until the next step or publish, or until a frame or command arrives
    const Clock::time_point wake =
        input_since_publish ? std::min(next, last_publish + min_interval) : next;
    std::unique_lock lock(inbox_mutex);
    inbox_ready.wait_until(lock, wake, [&] {
      return stopping || !frames.empty() || !commands.empty() || !releases.empty();
    });
  }
}

Server::Server(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}
Server::Server(Server&&) noexcept = default;
Server& Server::operator=(Server&&) noexcept = default;
Server::~Server() { Stop(); }

Result<Server> Server::Start(ServerSpec spec) {
  if (!(spec.publish_rate > 0 && spec.publish_rate <= 1000)) {
    return Error{"cannot start the server", "publish_rate", "not in (0, 1000] Hz"};
  }
  if (spec.port < 0 || spec.port > 65535) {
    return Error{"cannot start the server", "port", fmt::format("{} is not a port", spec.port)};
  }
  auto impl = std::make_shared<Impl>();
  auto live = LiveWorld::Create(spec.simulation, spec.placements, spec.ls_follow,
                                std::move(spec.scene_performers), std::move(spec.supervisors));
  if (!live) return live.error();
  impl->live.emplace(std::move(*live));
  impl->spec = std::move(spec);
  impl->scene_json = impl->live->SceneJson();
  for (const control::CharacterSetup& c : impl->live->spec().characters) {
    impl->names.push_back(c.name);
    impl->joints.push_back(c.motion.num_joints());
    impl->joint_names.push_back(c.motion.skeleton.names);
    std::set<std::string> bodies;
    for (const anim::Body& b : c.body.bodies) bodies.insert(b.name);
    impl->body_names.push_back(std::move(bodies));
  }
  impl->performers.resize(impl->names.size());

  // bind: a port in use is the user's error, said plainly
  const std::string where = fmt::format("{}:{}", impl->spec.host, impl->spec.port);
  boost::system::error_code ec;
  const auto address = net::ip::make_address(impl->spec.host, ec);
  if (ec) return Error{"cannot start the server", where, "not an IP address"};
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(impl->spec.port));
  impl->acceptor->open(endpoint.protocol(), ec);
  if (!ec) impl->acceptor->set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl->acceptor->bind(endpoint, ec);
  if (ec == net::error::address_in_use) {
    return Error{"cannot start the server", where,
                 "the port is in use (another server? pick another with --port, or 0)"};
  }
  if (!ec) impl->acceptor->listen(net::socket_base::max_listen_connections, ec);
  if (ec) return Error{"cannot start the server", where, ec.message()};
  impl->port = impl->acceptor->local_endpoint().port();

  impl->started = Clock::now();
  impl->Accept();
  impl->net_thread = std::thread([raw = impl.get()] { raw->ioc->run(); });
  impl->sim_thread = std::thread([raw = impl.get()] { raw->SimLoop(); });
  return Server(std::move(impl));
}

int Server::port() const { return impl_->port; }

std::string Server::url() const { return fmt::format("http://{}:{}", impl_->spec.host, port()); }

ServerStats Server::stats() const {
  const Impl& i = *impl_;
  ServerStats s;
  s.sim_time = i.sim_time;
  s.wall_time = std::chrono::duration<double>(Clock::now() - i.started).count();
  s.realtime_factor = i.rtf;
  s.steps = i.steps;
  s.missed_steps = i.missed;
  s.publishes = i.publishes;
  s.dropped_messages = i.dropped_messages;
  s.dropped_inbox = i.dropped_inbox;
  s.faults = i.faults;
  s.performers = i.n_performers;
  s.viewers = i.n_viewers;
  s.controllers = i.n_controllers;
  if (i.sim_thread.joinable())
    s.sim_cpu_seconds = ThreadCpuSeconds(impl_->sim_thread.native_handle());
  if (i.net_thread.joinable())
    s.net_cpu_seconds = ThreadCpuSeconds(impl_->net_thread.native_handle());
  return s;
}

void Server::Stop() {
  if (!impl_) return;
  Impl& i = *impl_;
  std::call_once(i.stop_once, [&i] {
    i.stopping = true;
    i.inbox_ready.notify_all();
    if (i.sim_thread.joinable()) i.sim_thread.join();
    // close every connection politely, then give the closes half a second
    net::post(*i.ioc, [&i] { i.CloseAll(); });
    std::optional<net::steady_timer> timer(std::in_place, *i.ioc, std::chrono::milliseconds(500));
    timer->async_wait([&i](beast::error_code) { i.ioc->stop(); });
    if (i.net_thread.joinable()) i.net_thread.join();
    // handlers still pending hold the last sessions; they go with the io_context
    i.dead = true;
    i.acceptor.reset();
    timer.reset();
    i.ioc.reset();
    i.sessions.clear();
    i.viewers.clear();
    i.performers.clear();
  });
}

}  // namespace tandem::server
