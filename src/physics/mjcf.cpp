// MJCF text for characters, objects and the ground.
#include "mjcf.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace tandem::physics {
namespace {

std::string Num(double v) { return fmt::format("{:.6g}", std::abs(v) < 1e-12 ? 0.0 : v); }
std::string Vec(const Vec3& v) {
  return fmt::format("{} {} {}", Num(v.x()), Num(v.y()), Num(v.z()));
}
std::string QuatText(const Quat& q) {
  return fmt::format("{} {} {} {}", Num(q.w()), Num(q.x()), Num(q.y()), Num(q.z()));
}

void AppendBody(std::string& out, const CharacterSpec& c, int b, int depth, double x) {
  const anim::Body& body = c.body.bodies[b];
  const std::string indent(static_cast<std::size_t>(2 * depth), ' ');
  const std::string name = c.name + "/" + body.name;
  // the root starts lifted so the reference pose stands on the ground, characters side by side
  // 2 m apart so they do not overlap before their states are set (this is what MuJoCo's viewer
  // shows)
  const Vec3 pos =
      body.parent < 0 ? Vec3(x, 0, anim::StandingPelvisHeight(c.body)) : body.position_in_parent;
  // the reference pose is every joint's zero, so ranges are measured from standing
  const Quat quat = body.parent < 0 ? Quat::Identity() : body.rotation_in_parent;
  out += fmt::format("{}<body name=\"{}\" pos=\"{}\" quat=\"{}\">\n", indent, name, Vec(pos),
                     QuatText(quat));
  switch (body.kind) {
    case anim::BodyJointKind::kFree:
      out += fmt::format("{}  <freejoint name=\"{}\"/>\n", indent, name);
      break;
    case anim::BodyJointKind::kBall:
      out += fmt::format("{}  <joint name=\"{}\" type=\"ball\" range=\"0 {}\"/>\n", indent, name,
                         Num(body.range));
      break;
    case anim::BodyJointKind::kHinge:
      out += fmt::format("{}  <joint name=\"{}\" type=\"hinge\" axis=\"{}\" range=\"{} {}\"/>\n",
                         indent, name, Vec(body.hinge_axis), Num(body.hinge_min), Num(body.range));
      break;
  }
  if (body.box) {
    out += fmt::format(
        "{}  <geom name=\"{}\" type=\"box\" pos=\"{}\" quat=\"{}\" size=\"{}\" mass=\"{}\"/>\n",
        indent, name, Vec(body.box_center), QuatText(body.box_rotation), Vec(body.box_half_extents),
        Num(body.mass));
  } else if ((body.capsule_to - body.capsule_from).norm() < 1e-6) {
    out +=
        fmt::format("{}  <geom name=\"{}\" type=\"sphere\" pos=\"{}\" size=\"{}\" mass=\"{}\"/>\n",
                    indent, name, Vec(body.capsule_from), Num(body.radius), Num(body.mass));
  } else {
    out += fmt::format(
        "{}  <geom name=\"{}\" type=\"capsule\" fromto=\"{} {}\" size=\"{}\" mass=\"{}\"/>\n",
        indent, name, Vec(body.capsule_from), Vec(body.capsule_to), Num(body.radius),
        Num(body.mass));
  }
  for (int child = b + 1; child < c.body.num_bodies(); ++child) {
    if (c.body.bodies[child].parent == b) AppendBody(out, c, child, depth + 1, 0);
  }
  out += fmt::format("{}</body>\n", indent);
}

}  // namespace

std::string CharacterBodiesXml(const CharacterSpec& c, int depth, double x) {
  std::string out;
  AppendBody(out, c, 0, depth, x);
  return out;
}

// Collision bits (MuJoCo collides a pair if either's contype meets the other's conaffinity):
// bit 0 is the world (ground, objects), which meets everything; character i owns bit
// 1 + i % 30 and meets the world and every other character's bit, but not its own unless it
// has self-collision. Characters 30 apart share a bit and do not collide with each other.
constexpr unsigned kWorldBit = 1u;
constexpr unsigned kAllBits = 0x7FFFFFFFu;
unsigned CharacterBit(int index) { return 1u << (1 + index % 30); }

std::string CharacterDefaultsXml(const CharacterSpec& c, int index) {
  const unsigned own = CharacterBit(index);
  const unsigned affinity = c.self_collision ? kAllBits : (kAllBits & ~own);
  return fmt::format(
      "    <default class=\"{0}\">\n"
      "      <joint damping=\"{1}\" armature=\"{2}\"/>\n"
      "      <geom friction=\"{3} 0.005 0.0001\" contype=\"{4}\" conaffinity=\"{5}\" "
      "rgba=\"0.55 0.6 0.7 1\"/>\n"
      "    </default>\n",
      c.name, Num(c.joint_damping), Num(c.joint_armature), Num(c.friction), own, affinity);
}

std::string CharacterExcludesXml(const CharacterSpec& c) {
  // the trunk's capsules are wide; keep pelvis and thorax (two apart) from touching
  std::string out;
  const auto& m = c.body;
  const int pelvis = m.segment_to_body[static_cast<int>(anim::Segment::kPelvis)];
  const int thorax = m.segment_to_body[static_cast<int>(anim::Segment::kThorax)];
  if (pelvis >= 0 && thorax >= 0) {
    out += fmt::format("    <exclude body1=\"{0}/{1}\" body2=\"{0}/{2}\"/>\n", c.name,
                       m.bodies[pelvis].name, m.bodies[thorax].name);
  }
  return out;
}

std::string ObjectXml(const ObjectSpec& o) {
  std::string geom;
  switch (o.shape) {
    case Shape::kSphere:
      geom = fmt::format("type=\"sphere\" size=\"{}\"", Num(o.size.x()));
      break;
    case Shape::kBox:
      geom = fmt::format("type=\"box\" size=\"{}\"", Vec(o.size));
      break;
    case Shape::kCapsule:
      geom = fmt::format("type=\"capsule\" size=\"{} {}\"", Num(o.size.x()), Num(o.size.y()));
      break;
  }
  const std::string friction = fmt::format("friction=\"{} 0.005 0.0001\"", Num(o.friction));
  if (!o.dynamic) {
    return fmt::format(
        "    <geom name=\"object/{}\" {} pos=\"{}\" quat=\"{}\" {} rgba=\"0.5 0.5 0.45 1\"/>\n",
        o.name, geom, Vec(o.pose.translation), QuatText(o.pose.rotation), friction);
  }
  return fmt::format(
      "    <body name=\"object/{0}\" pos=\"{1}\" quat=\"{2}\">\n"
      "      <freejoint name=\"object/{0}\"/>\n"
      "      <geom name=\"object/{0}\" {3} mass=\"{4}\" {5} rgba=\"0.85 0.35 0.2 1\"/>\n"
      "    </body>\n",
      o.name, Vec(o.pose.translation), QuatText(o.pose.rotation), geom, Num(o.mass), friction);
}

std::string WorldXml(const WorldSpec& spec) {
  std::string out = "<mujoco model=\"tandem\">\n";
  out += "  <compiler angle=\"radian\" inertiafromgeom=\"true\" autolimits=\"true\"/>\n";
  out += fmt::format("  <option timestep=\"{}\" gravity=\"{}\" integrator=\"Euler\"/>\n",
                     Num(spec.timestep), Vec(spec.gravity));
  // buffers grow linearly with the scene: MuJoCo 2.2 allocates njmax x njmax matrices, so a
  // per-body allowance grew quadratically and made 16 characters need over 2 GB; a character
  // standing or falling makes tens of contacts and a few hundred constraint rows at most
  const std::size_t chars = spec.characters.size();
  const std::size_t objects = spec.objects.size();
  // the stack holds dense (nv x nv) and (njmax x nv) scratch while stepping, so it grows with
  // the degrees of freedom (a character has 43, an object 6) times the constraint rows
  const std::size_t nv = 43 * chars + 6 * objects;
  const std::size_t njmax = 200 + 150 * chars + 20 * objects;
  out += fmt::format("  <size nconmax=\"{}\" njmax=\"{}\" nstack=\"{}\"/>\n",
                     50 + 40 * chars + 10 * objects, njmax,
                     200000 + 60000 * chars + 3 * nv * nv + 4 * njmax * nv);
  out += "  <visual><headlight ambient=\"0.4 0.4 0.4\"/></visual>\n";
  out += "  <default>\n";
  out += fmt::format("    <geom contype=\"{}\" conaffinity=\"{}\"/>\n", kWorldBit, kAllBits);
  for (std::size_t i = 0; i < spec.characters.size(); ++i) {
    out += CharacterDefaultsXml(spec.characters[i], static_cast<int>(i));
  }
  out += "  </default>\n";
  out += "  <worldbody>\n";
  out += "    <light pos=\"0 0 6\" dir=\"0 0 -1\" directional=\"true\"/>\n";
  out += fmt::format(
      "    <geom name=\"ground\" type=\"plane\" size=\"0 0 0.05\" margin=\"{}\" friction=\"{} "
      "0.005 0.0001\" "
      "rgba=\"0.8 0.8 0.8 1\"/>\n",
      Num(spec.contact_margin), Num(spec.ground_friction));
  for (std::size_t i = 0; i < spec.characters.size(); ++i) {
    const CharacterSpec& c = spec.characters[i];
    // childclass puts every joint and geom of the character in its default class
    std::string bodies = CharacterBodiesXml(c, 2, 2.0 * static_cast<double>(i));
    const auto first_close = bodies.find('>');
    bodies.insert(first_close, fmt::format(" childclass=\"{}\"", c.name));
    out += bodies;
  }
  for (const ObjectSpec& o : spec.objects) out += ObjectXml(o);
  out += "  </worldbody>\n";
  std::string excludes;
  for (const CharacterSpec& c : spec.characters) excludes += CharacterExcludesXml(c);
  if (!excludes.empty()) out += "  <contact>\n" + excludes + "  </contact>\n";
  // grips: a ball joint between the body's anchor and the world (World::Create sets the world
  // side to the target); solref's time constant is how fast a miss is corrected
  if (!spec.grips.empty()) {
    out += "  <equality>\n";
    for (std::size_t g = 0; g < spec.grips.size(); ++g) {
      const GripSpec& grip = spec.grips[g];
      const CharacterSpec& c = spec.characters[grip.character];
      out += fmt::format(
          "    <connect name=\"grip/{}\" body1=\"{}/{}\" anchor=\"{}\" solref=\"{} 1\"/>\n", g,
          c.name, c.body.bodies[grip.body].name, Vec(grip.anchor_l), Num(grip.time_constant));
    }
    out += "  </equality>\n";
  }
  out += "</mujoco>\n";
  return out;
}

}  // namespace tandem::physics
