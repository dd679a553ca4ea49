#include "tandem/server/protocol.h"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

namespace tandem::server {
namespace {

using nlohmann::json;

static_assert(std::endian::native == std::endian::little, "the binary layout is little endian");

template <typename T>
T ReadAt(std::span<const std::byte> bytes, std::size_t offset) {
  T v;
  std::memcpy(&v, bytes.data() + offset, sizeof(T));
  return v;
}

template <typename T>
void Append(std::string& out, T v) {
  char raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  out.append(raw, sizeof(T));
}

Error FrameError(std::string where, std::string why) {
  return Error{"bad pose frame", std::move(where), std::move(why)};
}

// a unit quaternion from four finite numbers, or why not
Result<Quat> CheckedQuat(double w, double x, double y, double z, const std::string& where) {
  if (!std::isfinite(w) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
    return FrameError(where, "not a finite number (NaN or inf)");
  }
  Quat q(w, x, y, z);
  const double n = q.norm();
  if (n < 0.5 || n > 2.0)
    return FrameError(where, fmt::format("quaternion norm {:.3g}, not unit", n));
  q.coeffs() /= n;
  return q;
}

Result<json> ParseJson(std::string_view text, std::string_view what) {
  try {
    json j = json::parse(text);
    if (!j.is_object()) return Error{std::string(what), "message", "not a JSON object"};
    return j;
  } catch (const json::exception& e) {
    return Error{std::string(what), "message", fmt::format("malformed JSON ({})", e.what())};
  }
}

// The message's "type", or "" when it has none or it is not a string: json::value would throw
// for {"type": 1}, and nothing above the protocol catches (one such message took the server down).
std::string TypeOf(const json& j) {
  const auto it = j.find("type");
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

// reads an optional field of type T; an error names the field
template <typename T>
Result<std::optional<T>> Field(const json& j, const char* name, std::string_view what) {
  const auto it = j.find(name);
  if (it == j.end()) return std::optional<T>{};
  try {
    if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
      // nlohmann's get<int> of 1e20 is undefined behaviour and of -1 into uint32 a silent wrap:
      // integers must be JSON integers in T's range
      const bool in_range =
          it->is_number_unsigned()
              ? it->template get<std::uint64_t>() <=
                    static_cast<std::uint64_t>(std::numeric_limits<T>::max())
              : it->is_number_integer() &&
                    it->template get<std::int64_t>() >=
                        static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
                    it->template get<std::int64_t>() <=
                        static_cast<std::int64_t>(std::numeric_limits<T>::max());
      if (!in_range) {
        return Error{std::string(what), name,
                     fmt::format("not an integer in [{}, {}] ({})", std::numeric_limits<T>::min(),
                                 std::numeric_limits<T>::max(), it->dump())};
      }
    }
    T v = it->template get<T>();
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(v)) return Error{std::string(what), name, "not a finite number"};
    }
    return std::optional<T>(std::move(v));
  } catch (const json::exception&) {
    return Error{std::string(what), name, fmt::format("wrong type ({})", it->type_name())};
  }
}

Result<std::optional<Vec3>> Vec3Field(const json& j, const char* name, std::string_view what) {
  auto v = Field<std::vector<double>>(j, name, what);
  if (!v) return v.error();
  if (!*v) return std::optional<Vec3>{};
  if ((*v)->size() != 3) return Error{std::string(what), name, "needs 3 numbers"};
  for (double x : **v) {
    if (!std::isfinite(x)) return Error{std::string(what), name, "not a finite number"};
  }
  return std::optional<Vec3>(Vec3((**v)[0], (**v)[1], (**v)[2]));
}

}  // namespace

std::string EncodePoseFrame(const PoseFrame& frame) {
  std::string out;
  out.reserve(kPoseHeaderBytes + 16 * frame.rotations.size());
  Append<std::uint32_t>(out, kPoseMagic);
  Append<std::uint32_t>(out, frame.seq);
  Append<double>(out, frame.time);
  Append<std::uint16_t>(out, static_cast<std::uint16_t>(frame.rotations.size()));
  Append<std::uint16_t>(out, 0);
  for (int i = 0; i < 3; ++i) Append<float>(out, static_cast<float>(frame.root[i]));
  for (const Quat& q : frame.rotations) {
    for (double v : {q.w(), q.x(), q.y(), q.z()}) Append<float>(out, static_cast<float>(v));
  }
  return out;
}

Result<PoseFrame> DecodePoseFrame(std::span<const std::byte> bytes, int expected_joints) {
  if (bytes.size() < kPoseHeaderBytes) {
    return FrameError("header", fmt::format("{} bytes, shorter than the {}-byte header",
                                            bytes.size(), kPoseHeaderBytes));
  }
  if (ReadAt<std::uint32_t>(bytes, 0) != kPoseMagic) {
    return FrameError("magic", "not a Tandem pose frame (expected \"TDP1\")");
  }
  PoseFrame f;
  f.seq = ReadAt<std::uint32_t>(bytes, 4);
  f.time = ReadAt<double>(bytes, 8);
  const int joints = ReadAt<std::uint16_t>(bytes, 16);
  if (joints != expected_joints) {
    return FrameError("num_joints", fmt::format("{} joints, the character's skeleton has {}",
                                                joints, expected_joints));
  }
  const std::size_t size = kPoseHeaderBytes + 16 * static_cast<std::size_t>(joints);
  if (bytes.size() != size) {
    return FrameError("size",
                      fmt::format("{} bytes, {} joints need {}", bytes.size(), joints, size));
  }
  if (!std::isfinite(f.time)) return FrameError("time", "not a finite number (NaN or inf)");
  for (int i = 0; i < 3; ++i) {
    const float v = ReadAt<float>(bytes, 20 + 4 * i);
    if (!std::isfinite(v)) return FrameError("root", "not a finite number (NaN or inf)");
    f.root[i] = v;
  }
  f.rotations.resize(joints);
  for (int j = 0; j < joints; ++j) {
    const std::size_t o = kPoseHeaderBytes + 16 * static_cast<std::size_t>(j);
    auto q = CheckedQuat(ReadAt<float>(bytes, o), ReadAt<float>(bytes, o + 4),
                         ReadAt<float>(bytes, o + 8), ReadAt<float>(bytes, o + 12),
                         fmt::format("rotations[{}]", j));
    if (!q) return q.error();
    f.rotations[j] = *q;
  }
  return f;
}

Result<PoseFrame> ParsePoseJson(std::string_view text, int expected_joints) {
  auto j = ParseJson(text, "bad pose frame");
  if (!j) return j.error();
  if (TypeOf(*j) != "pose") {
    return FrameError("type", "a performer sends {\"type\":\"pose\",...} or binary frames");
  }
  PoseFrame f;
  auto seq = Field<std::uint32_t>(*j, "seq", "bad pose frame");
  if (!seq) return seq.error();
  f.seq = seq->value_or(0);
  auto time = Field<double>(*j, "time", "bad pose frame");
  if (!time) return time.error();
  f.time = time->value_or(0);
  auto root = Vec3Field(*j, "root", "bad pose frame");
  if (!root) return root.error();
  if (!*root) return FrameError("root", "missing");
  f.root = **root;
  const auto rot = j->find("rotations");
  if (rot == j->end() || !rot->is_array()) return FrameError("rotations", "missing or not a list");
  if (static_cast<int>(rot->size()) != expected_joints) {
    return FrameError("rotations", fmt::format("{} joints, the character's skeleton has {}",
                                               rot->size(), expected_joints));
  }
  f.rotations.resize(expected_joints);
  for (int i = 0; i < expected_joints; ++i) {
    const json& q = (*rot)[i];
    const std::string where = fmt::format("rotations[{}]", i);
    if (!q.is_array() || q.size() != 4) return FrameError(where, "needs [w, x, y, z]");
    for (const json& v : q) {
      // nlohmann writes NaN and inf as null; both are refused here
      if (!v.is_number())
        return FrameError(where, "not a finite number (NaN, inf or not a number)");
    }
    auto checked = CheckedQuat(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                               q[3].get<double>(), where);
    if (!checked) return checked.error();
    f.rotations[i] = *checked;
  }
  return f;
}

std::string_view RoleName(Role role) {
  switch (role) {
    case Role::kPerform:
      return "perform";
    case Role::kView:
      return "view";
    case Role::kControl:
      return "control";
  }
  return "?";
}

std::optional<Role> RoleFromPath(std::string_view path) {
  if (const auto q = path.find('?'); q != std::string_view::npos) path = path.substr(0, q);
  if (path == "/perform") return Role::kPerform;
  if (path == "/view") return Role::kView;
  if (path == "/control") return Role::kControl;
  return std::nullopt;
}

Result<Hello> ParseHello(std::string_view text, Role role) {
  constexpr std::string_view what = "bad hello";
  auto j = ParseJson(text, what);
  if (!j) return j.error();
  if (TypeOf(*j) != "hello") {
    return Error{std::string(what), "type", "the first message must be {\"type\":\"hello\",...}"};
  }
  Hello h;
  auto protocol = Field<int>(*j, "protocol", what);
  if (!protocol) return protocol.error();
  if (!*protocol) return Error{std::string(what), "protocol", "missing"};
  h.protocol = **protocol;
  if (h.protocol != kProtocolVersion) {
    return Error{"unsupported protocol", "protocol",
                 fmt::format("client speaks version {}, this server speaks {}", h.protocol,
                             kProtocolVersion)};
  }
  auto client = Field<std::string>(*j, "client", what);
  if (!client) return client.error();
  h.client = client->value_or("");
  if (role == Role::kPerform) {
    auto character = Field<std::string>(*j, "character", what);
    if (!character) return character.error();
    if (!*character || (*character)->empty()) {
      return Error{std::string(what), "character", "a performer must name its character"};
    }
    h.character = **character;
    auto rate = Field<double>(*j, "rate", what);
    if (!rate) return rate.error();
    h.rate = rate->value_or(60.0);
    if (!(h.rate > 0 && h.rate <= 1000))
      return Error{std::string(what), "rate", "not in (0, 1000] Hz"};
  }
  return h;
}

Result<Command> ParseCommand(std::string_view text) {
  constexpr std::string_view what = "bad control command";
  auto parsed = ParseJson(text, what);
  if (!parsed) return parsed.error();
  const json& j = *parsed;
  auto type = Field<std::string>(j, "type", what);
  if (!type) return type.error();
  const std::string t = type->value_or("");
  auto str = [&](const char* name, std::string& out, bool required) -> Status {
    auto v = Field<std::string>(j, name, what);
    if (!v) return v.error();
    if (*v) out = **v;
    if (required && out.empty()) return Error{std::string(what), name, "missing"};
    return {};
  };
  auto num = [&](const char* name, double& out, double lo, double hi) -> Status {
    auto v = Field<double>(j, name, what);
    if (!v) return v.error();
    if (*v) out = **v;
    if (!(out >= lo && out <= hi)) {
      return Error{std::string(what), name, fmt::format("{} is not in [{}, {}]", out, lo, hi)};
    }
    return {};
  };
  auto vec = [&](const char* name, Vec3& out, double limit) -> Status {
    auto v = Vec3Field(j, name, what);
    if (!v) return v.error();
    if (*v) out = **v;
    if (!(out.norm() <= limit))
      return Error{std::string(what), name, fmt::format("longer than {}", limit)};
    return {};
  };
  if (t == "throw") {
    ThrowCommand c;
    if (auto s = str("character", c.character, true); !s) return s.error();
    if (auto s = str("body", c.body, false); !s) return s.error();
    if (auto s = num("speed", c.speed, 0.1, 50); !s) return s.error();
    if (auto s = vec("from", c.from, 20); !s) return s.error();
    return Command(c);
  }
  if (t == "push") {
    PushCommand c;
    if (auto s = str("character", c.character, true); !s) return s.error();
    if (auto s = str("body", c.body, false); !s) return s.error();
    if (auto s = vec("force", c.force, 1e4); !s) return s.error();
    if (auto s = num("duration", c.duration, 1e-3, 2); !s) return s.error();
    return Command(c);
  }
  if (t == "set") {
    SetCommand c;
    if (auto s = str("character", c.character, true); !s) return s.error();
    auto opt = [&](const char* name, std::optional<double>& out, double lo, double hi) -> Status {
      if (!j.contains(name)) return {};
      double v = 0;
      if (auto s = num(name, v, lo, hi); !s) return s;
      out = v;
      return {};
    };
    if (auto s = opt("alpha", c.alpha, 0, 1); !s) return s.error();
    if (auto s = opt("kp", c.kp, 1e-3, 1e7); !s) return s.error();
    if (auto s = opt("dp", c.dp, 1e-3, 1e6); !s) return s.error();
    if (auto s = opt("kq", c.kq, 1e-3, 1e5); !s) return s.error();
    if (auto s = opt("dq", c.dq, 1e-3, 1e4); !s) return s.error();
    if (j.contains("y")) {
      if (j["y"].is_null()) {
        c.y = std::optional<double>{};
      } else {
        std::optional<double> y;
        if (auto s = opt("y", y, 0, 1); !s) return s.error();
        c.y = y;
      }
    }
    return Command(c);
  }
  if (t == "pause" || t == "resume") {
    PauseCommand c{.paused = t == "pause"};
    return Command(c);
  }
  if (t == "step") {
    double steps = 1;
    if (auto s = num("steps", steps, 1, 10000); !s) return s.error();
    return Command(StepCommand{.steps = static_cast<int>(steps)});
  }
  if (t == "reset") return Command(ResetCommand{});
  if (t == "steer") {
    SteerCommand c;
    if (auto s = num("distance", c.distance, -2, 2); !s) return s.error();
    if (auto s = num("turn", c.turn, -2, 2); !s) return s.error();
    return Command(c);
  }
  if (t == "ping") {
    double id = 0;
    if (auto s = num("id", id, -1e15, 1e15); !s) return s.error();
    return Command(PingCommand{.id = id});
  }
  return Error{
      std::string(what), "type",
      fmt::format("unknown command \"{}\" (throw, push, set, pause, resume, step, reset, ping, "
                  "steer)",
                  t)};
}

std::string ErrorJson(const Error& error) {
  return json{{"type", "error"}, {"what", error.what}, {"where", error.where}, {"why", error.why}}
      .dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace tandem::server
