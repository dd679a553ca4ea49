#include "tandem/server/state_json.h"

#include <fmt/format.h>

#include <cmath>
#include <iterator>

#include "tandem/server/protocol.h"

namespace tandem::server {
namespace {

void AppendTransform(std::string& out, const Transform& t) {
  const Vec3& p = t.translation;
  const Quat& q = t.rotation;
  fmt::format_to(std::back_inserter(out), "{:.4f},{:.4f},{:.4f},{:.5f},{:.5f},{:.5f},{:.5f}", p.x(),
                 p.y(), p.z(), q.w(), q.x(), q.y(), q.z());
}

void AppendVec(std::string& out, const Vec3& v) {
  fmt::format_to(std::back_inserter(out), "[{:.4f},{:.4f},{:.4f}]", v.x(), v.y(), v.z());
}

// a JSON string literal (names come from scene files and may hold anything)
void AppendString(std::string& out, std::string_view s) {
  out += '"';
  for (char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      fmt::format_to(std::back_inserter(out), "\\u{:04x}", static_cast<int>(ch));
    } else {
      out += ch;
    }
  }
  out += '"';
}

void AppendTransforms(std::string& out, std::span<const Transform> ts) {
  out += '[';
  for (std::size_t i = 0; i < ts.size(); ++i) {
    if (i) out += ',';
    AppendTransform(out, ts[i]);
  }
  out += ']';
}

}  // namespace

std::string SceneJson(const control::SimulationSpec& spec) {
  std::string out = fmt::format("{{\"type\":\"scene\",\"protocol\":{},\"timestep\":{},",
                                kProtocolVersion, spec.timestep);
  out += "\"characters\":[";
  for (std::size_t c = 0; c < spec.characters.size(); ++c) {
    const control::CharacterSetup& setup = spec.characters[c];
    if (c) out += ',';
    out += "{\"name\":";
    AppendString(out, setup.name);
    fmt::format_to(std::back_inserter(out), ",\"joints\":{},\"bodies\":[",
                   setup.motion.num_joints());
    for (int b = 0; b < setup.body.num_bodies(); ++b) {
      const anim::Body& body = setup.body.bodies[b];
      if (b) out += ',';
      out += "{\"name\":";
      AppendString(out, body.name);
      fmt::format_to(std::back_inserter(out),
                     ",\"parent\":{},\"radius\":{:.4f},\"from\":", body.parent, body.radius);
      AppendVec(out, body.capsule_from);
      out += ",\"to\":";
      AppendVec(out, body.capsule_to);
      if (body.box) {
        out += ",\"box\":{\"center\":";
        AppendVec(out, body.box_center);
        const Quat& q = body.box_rotation;
        fmt::format_to(std::back_inserter(out), ",\"rotation\":[{:.5f},{:.5f},{:.5f},{:.5f}]",
                       q.w(), q.x(), q.y(), q.z());
        out += ",\"half\":";
        AppendVec(out, body.box_half_extents);
        out += '}';
      }
      out += '}';
    }
    out += "]}";
  }
  out += "],\"objects\":[";
  for (std::size_t o = 0; o < spec.objects.size(); ++o) {
    const physics::ObjectSpec& obj = spec.objects[o];
    if (o) out += ',';
    out += "{\"name\":";
    AppendString(out, obj.name);
    const char* shape = obj.shape == physics::Shape::kBox       ? "box"
                        : obj.shape == physics::Shape::kCapsule ? "capsule"
                                                                : "sphere";
    fmt::format_to(std::back_inserter(out), ",\"shape\":\"{}\",\"dynamic\":{},\"size\":", shape,
                   obj.dynamic);
    AppendVec(out, obj.size);
    out += '}';
  }
  out += "]}";
  return out;
}

std::string StateJson(double time, double realtime_factor, bool paused, std::uint64_t seq,
                      std::span<const CharacterFrame> characters,
                      std::span<const Transform> objects_w, std::span<const LiveEvent> events) {
  std::string out;
  out.reserve(4096 * (1 + characters.size()));
  fmt::format_to(std::back_inserter(out),
                 "{{\"type\":\"state\",\"seq\":{},\"time\":{:.4f},\"rtf\":{:.3f},\"paused\":{},"
                 "\"characters\":[",
                 seq, time, realtime_factor, paused);
  for (std::size_t c = 0; c < characters.size(); ++c) {
    const CharacterFrame& ch = characters[c];
    if (c) out += ',';
    out += "{\"name\":";
    AppendString(out, ch.name);
    fmt::format_to(std::back_inserter(out),
                   ",\"live\":{},\"performer_seq\":{},\"error\":{:.5f},\"bodies\":", ch.live,
                   ch.performer_seq, ch.error);
    AppendTransforms(out, ch.bodies_w);
    out += ",\"target\":";
    AppendTransforms(out, ch.target_w);
    out += ",\"y\":[";
    for (std::size_t b = 0; b < ch.bodies_w.size(); ++b) {
      const double y = b < ch.y.size() ? ch.y[b] : ch.default_y;
      fmt::format_to(std::back_inserter(out), "{}{:.3f}", b ? "," : "", y);
    }
    out += ']';
    if (!ch.controller.empty()) {
      out += ",\"controller\":";
      AppendString(out, ch.controller);
      out += ch.dynamic ? ",\"dynamic\":true" : ",\"dynamic\":false";
    }
    if (ch.ls) {
      out += ",\"ls\":{\"x\":[";
      for (std::size_t b = 0; b < ch.ls->x.size(); ++b) {
        fmt::format_to(std::back_inserter(out), "{}{:.3f}", b ? "," : "", ch.ls->x[b]);
      }
      fmt::format_to(std::back_inserter(out),
                     "],\"example_time\":{:.4f},\"action\":", ch.ls->example_time);
      AppendString(out, ch.ls->action);
      out += ",\"following\":";
      out += ch.ls->following < 0 ? "null" : ch.ls->following ? "true" : "false";
      out += '}';
    }
    out += '}';
  }
  out += "],\"objects\":";
  AppendTransforms(out, objects_w);
  out += ",\"events\":[";
  for (std::size_t i = 0; i < events.size(); ++i) {
    const LiveEvent& e = events[i];
    fmt::format_to(std::back_inserter(out), "{}{{\"kind\":", i ? "," : "");
    AppendString(out, e.kind);
    fmt::format_to(std::back_inserter(out), ",\"time\":{:.4f},\"who\":", e.time);
    AppendString(out, e.who);
    out += ",\"detail\":";
    AppendString(out, e.detail);
    for (const control::EventField& f : e.fields) {
      out += ',';
      AppendString(out, f.key);
      out += ':';
      if (const double* v = std::get_if<double>(&f.value)) {
        // a number the JSON can hold (a payload is never NaN; guard anyway)
        fmt::format_to(std::back_inserter(out), "{}", std::isfinite(*v) ? *v : 0.0);
      } else {
        AppendString(out, std::get<std::string>(f.value));
      }
    }
    out += '}';
  }
  out += "]}";
  return out;
}

LiveEvent ToLiveEvent(const control::SimulationEvent& e) {
  return {std::string(control::EventKindName(e.kind)), e.time, e.character, e.detail, e.fields};
}

}  // namespace tandem::server
