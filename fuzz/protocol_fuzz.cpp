// libFuzzer target for the live server's wire protocol (server/protocol.h): what performers,
// viewers and control clients send over the network.
//
// Bytes from a socket must give a message or a tandem::Error with a reason, never a crash. Every
// input goes to every reader; a message that reads must hold what protocol.h promises (unit
// quaternions, finite numbers, commands in their documented ranges), and a pose frame must come
// back from EncodePoseFrame -> DecodePoseFrame as it went in, to float precision.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include "check.h"
#include "tandem/server/protocol.h"

namespace {

using tandem::fuzz::Check;
using tandem::fuzz::Fail;
using tandem::fuzz::Refused;

namespace srv = tandem::server;

void CheckFrame(const srv::PoseFrame& f, int joints, const char* reader) {
  Check(static_cast<int>(f.rotations.size()) == joints, reader, "joint count");
  Check(std::isfinite(f.time) && f.root.allFinite(), reader, "a non-finite time or root");
  for (const tandem::Quat& q : f.rotations) {
    Check(q.coeffs().allFinite() && std::abs(q.norm() - 1) < 1e-6, reader, "not a unit quaternion");
  }
  // the binary form carries the frame as float32: it must come back to that precision
  const std::string bytes = srv::EncodePoseFrame(f);
  auto back = srv::DecodePoseFrame(std::as_bytes(std::span(bytes)), joints);
  if (!back) Fail("an accepted frame does not decode once encoded", back.error().message());
  Check(back->seq == f.seq, reader, "seq changed through encode -> decode");
  for (int j = 0; j < joints; ++j) {
    Check(back->rotations[j].angularDistance(f.rotations[j]) < 1e-3, reader,
          "a rotation changed through encode -> decode");
  }
}

bool InRange(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

void CheckCommand(const srv::Command& command) {
  if (const auto* t = std::get_if<srv::ThrowCommand>(&command)) {
    Check(std::isfinite(t->speed) && t->speed > 0 && t->from.allFinite(), "throw", "out of range");
  } else if (const auto* p = std::get_if<srv::PushCommand>(&command)) {
    Check(p->force.allFinite() && p->duration > 0 && p->duration <= 2, "push", "out of range");
  } else if (const auto* s = std::get_if<srv::SetCommand>(&command)) {
    Check(!s->alpha || InRange(*s->alpha, 0, 1), "set", "alpha out of [0, 1]");
    Check(!s->y || !*s->y || InRange(**s->y, 0, 1), "set", "y out of [0, 1]");
    for (const auto& gain : {s->kp, s->dp, s->kq, s->dq}) {
      Check(!gain || (std::isfinite(*gain) && *gain > 0), "set", "a gain that is not > 0");
    }
  } else if (const auto* st = std::get_if<srv::StepCommand>(&command)) {
    Check(st->steps >= 1 && st->steps <= 10000, "step", "steps out of [1, 10000]");
  } else if (const auto* sr = std::get_if<srv::SteerCommand>(&command)) {
    Check(InRange(sr->distance, -2, 2) && InRange(sr->turn, -2, 2), "steer", "out of [-2, 2]");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto bytes = std::as_bytes(std::span(data, size));

  // a binary frame is checked against the joint count it declares, so a well-formed one gets
  // through to the payload checks; JSON frames against the small rigs the seeds use
  const int declared = size >= 18 ? data[16] | (data[17] << 8) : 1;
  if (auto f = srv::DecodePoseFrame(bytes, declared); !Refused(f, "DecodePoseFrame")) {
    CheckFrame(*f, declared, "DecodePoseFrame");
  }
  for (int joints : {1, 2, 3}) {
    if (auto f = srv::ParsePoseJson(text, joints); !Refused(f, "ParsePoseJson")) {
      CheckFrame(*f, joints, "ParsePoseJson");
    }
  }
  for (srv::Role role : {srv::Role::kPerform, srv::Role::kView, srv::Role::kControl}) {
    if (auto h = srv::ParseHello(text, role); !Refused(h, "ParseHello")) {
      Check(h->protocol == srv::kProtocolVersion, "ParseHello", "another protocol version");
      Check(role != srv::Role::kPerform || InRange(h->rate, 1e-300, 1000), "ParseHello",
            "rate out of (0, 1000]");
    }
  }
  if (auto c = srv::ParseCommand(text); !Refused(c, "ParseCommand")) CheckCommand(*c);
  return 0;
}
