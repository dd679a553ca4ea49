// The live server's wire protocol (docs/protocol.md), as plain data and pure functions: pose frames
// from performers (binary and JSON), control commands, and the version handshake. Nothing here
// touches a socket, so every bad-input path is testable on its own; the server turns each Error
// into one log line and closes the connection that sent it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "tandem/core/error.h"
#include "tandem/core/math.h"

namespace tandem::server {

// Bumped on any incompatible change of a message; the hello must name it.
inline constexpr int kProtocolVersion = 1;
// "TDP1" little endian: the first four bytes of a binary pose frame.
inline constexpr std::uint32_t kPoseMagic = 0x31504454;
// [bytes] the fixed part of a binary pose frame (docs/protocol.md has the layout).
inline constexpr std::size_t kPoseHeaderBytes = 32;
// Joint counts above this are refused before anything is allocated.
inline constexpr int kMaxJoints = 1024;

// One pose of a performer's skeleton, in the performer's frame (Z up, metres).
struct PoseFrame {
  std::uint32_t seq = 0;        // performer's frame counter, echoed in acks and view states
  double time = 0;              // [s] performer's clock (informative)
  Vec3 root = Vec3::Zero();     // [m] root joint translation
  std::vector<Quat> rotations;  // (njoints) local joint rotations, unit
};

// Encodes a frame in the binary layout (float32 payload).
std::string EncodePoseFrame(const PoseFrame& frame);
// Decodes and checks a binary frame: magic, size = header + 16 * njoints, joint count equal to
// `expected_joints`, every number finite, every quaternion of norm in [0.5, 2] (then normalized).
Result<PoseFrame> DecodePoseFrame(std::span<const std::byte> bytes, int expected_joints);
// The same checks for the JSON form {"type":"pose","seq":..,"time":..,"root":[3],
// "rotations":[[w,x,y,z],...]}.
Result<PoseFrame> ParsePoseJson(std::string_view text, int expected_joints);

enum class Role { kPerform, kView, kControl };
std::string_view RoleName(Role role);
// The role an endpoint path serves ("/perform", "/view", "/control"), if any.
std::optional<Role> RoleFromPath(std::string_view path);

// The first message of every WebSocket connection.
struct Hello {
  int protocol = 0;
  std::string character;  // perform: the character to drive
  double rate = 60;       // perform: [Hz] nominal frame rate, (0, 1000]
  std::string client;     // free text, for the log
};
Result<Hello> ParseHello(std::string_view text, Role role);

// Control commands (JSON on /control). Bodies are named by segment ("thorax", "hand_l").
struct ThrowCommand {
  std::string character;
  std::string body = "thorax";
  double speed = 6;             // [m/s] > 0
  Vec3 from = Vec3(2, 0, 0.3);  // [m] start relative to the body, character frame (x forward)
  double radius = 0.1;          // informative: the server's projectile pool has fixed balls
};
struct PushCommand {
  std::string character;
  std::string body = "thorax";
  Vec3 force = Vec3(0, 300, 0);  // [N] world
  double duration = 0.1;         // [s] (0, 2]
};
// Changes of one character's controller; unset fields keep their value.
struct SetCommand {
  std::string character;
  std::optional<double> alpha;             // [0, 1]
  std::optional<std::optional<double>> y;  // [0, 1] fixed y, or null: back to the support rule
  std::optional<double> kp, dp, kq, dq;    // > 0
};
struct PauseCommand {
  bool paused = true;
};
struct StepCommand {
  int steps = 1;  // physics steps, [1, 10000]
};
struct ResetCommand {};
// Answered at once with {"type":"pong","id":..} (the viewer's latency figure); the simulation
// never sees it.
struct PingCommand {
  double id = 0;
};
// Steers the user-controlled character of a CIPC scene (`tandem serve --cipc`, the viewer's
// arrow keys): its desired distance and turning rate change by these (paper 3, Section 6).
struct SteerCommand {
  double distance = 0;  // [m] added to the distance offset D, [-2, 2]
  double turn = 0;      // [rad/s] added to the turn offset W, [-2, 2]
};
using Command = std::variant<ThrowCommand, PushCommand, SetCommand, PauseCommand, StepCommand,
                             ResetCommand, PingCommand, SteerCommand>;

Result<Command> ParseCommand(std::string_view text);

// {"type":"error","what":..,"where":..,"why":..} sent before a fault closes a connection.
std::string ErrorJson(const Error& error);

}  // namespace tandem::server
