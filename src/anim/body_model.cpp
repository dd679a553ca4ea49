#include "tandem/anim/body_model.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>

#include "internal/foot_track.h"
#include "tandem/anim/kinematics.h"

namespace tandem::anim {
namespace {

constexpr double kDeg = kPi / 180.0;
constexpr double kTissueDensity = 1000.0;  // [kg/m^3] close to the body's mean density

// clang-format off
// mass fractions: de Leva (1996) Table 4, male; the trunk's three parts are the lower, middle and
// upper trunk. Ranges and strengths are round figures of adult joint ranges of motion and peak
// isometric torques, scaled later by total mass / 70 kg.
constexpr SegmentTraits kTraits[kNumSegments] = {
    {0.1117, BodyJointKind::kFree,  0.0,        0.0},    // pelvis (lower trunk)
    {0.1633, BodyJointKind::kBall,  40 * kDeg,  300.0},  // abdomen (middle trunk)
    {0.1596, BodyJointKind::kBall,  40 * kDeg,  300.0},  // thorax (upper trunk)
    {0.0694, BodyJointKind::kBall,  60 * kDeg,  50.0},   // head and neck
    {0.0271, BodyJointKind::kBall,  160 * kDeg, 100.0},  // upper arm
    {0.0162, BodyJointKind::kHinge, 150 * kDeg, 80.0},   // forearm (elbow)
    {0.0061, BodyJointKind::kBall,  80 * kDeg,  20.0},   // hand (wrist)
    {0.0271, BodyJointKind::kBall,  160 * kDeg, 100.0},
    {0.0162, BodyJointKind::kHinge, 150 * kDeg, 80.0},
    {0.0061, BodyJointKind::kBall,  80 * kDeg,  20.0},
    {0.1416, BodyJointKind::kBall,  120 * kDeg, 250.0},  // thigh (hip)
    {0.0433, BodyJointKind::kHinge, 150 * kDeg, 200.0},  // shank (knee)
    {0.0137, BodyJointKind::kBall,  50 * kDeg,  120.0},  // foot (ankle)
    {0.1416, BodyJointKind::kBall,  120 * kDeg, 250.0},
    {0.0433, BodyJointKind::kHinge, 150 * kDeg, 200.0},
    {0.0137, BodyJointKind::kBall,  50 * kDeg,  120.0},
};
constexpr std::string_view kSegmentNames[kNumSegments] = {
    "pelvis", "abdomen", "thorax", "head", "upper_arm_l", "forearm_l", "hand_l", "upper_arm_r",
    "forearm_r", "hand_r", "thigh_l", "shank_l", "foot_l", "thigh_r", "shank_r", "foot_r"};
// clang-format on

// Lower-case name without a namespace prefix ("mixamorig:LeftArm" -> "leftarm") or the iClone
// "CC_Base_" prefix.
std::string Normalize(std::string_view name) {
  if (const auto colon = name.rfind(':'); colon != std::string_view::npos) {
    name = name.substr(colon + 1);
  }
  std::string s(name);
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (s.rfind("cc_base_", 0) == 0) s = s.substr(8);
  return s;
}

bool Contains(const std::string& s, std::initializer_list<std::string_view> words) {
  return std::any_of(words.begin(), words.end(),
                     [&](std::string_view w) { return s.find(w) != std::string::npos; });
}

// Which side a joint name says: +1 left, -1 right, 0 neither.
int NameSide(std::string_view original) {
  const std::string s = Normalize(original);
  std::string_view raw = original;
  if (const auto colon = raw.rfind(':'); colon != std::string_view::npos) {
    raw = raw.substr(colon + 1);
  }
  if (Contains(s, {"left"})) return 1;
  if (Contains(s, {"right"})) return -1;
  auto token_side = [&](char c) {
    // "l_", "_l", "_l_", ".l", "l." and camel case "lShldr"/"LHipJoint"
    const std::string lower(1, c);
    if (s.rfind(lower + "_", 0) == 0 || s.rfind(lower + ".", 0) == 0) return true;
    if (s.size() >= 2 && (s.ends_with("_" + lower) || s.ends_with("." + lower))) return true;
    if (s.find("_" + lower + "_") != std::string::npos) return true;
    return raw.size() >= 2 && std::tolower(static_cast<unsigned char>(raw[0])) == c &&
           std::isupper(static_cast<unsigned char>(raw[1]));
  };
  if (token_side('l')) return 1;
  if (token_side('r')) return -1;
  // all lower case, as in the CMU ASF/AMC names: "lhumerus", "rfemur"
  static constexpr std::string_view kParts[] = {
      "hip",     "femur", "tibia",    "foot",     "toe",      "clavicle", "humerus", "radius",
      "wrist",   "hand",  "finger",   "thumb",    "shoulder", "shldr",    "arm",     "forearm",
      "leg",     "upleg", "knee",     "ankle",    "elbow",    "thigh",    "shin",    "collar",
      "buttock", "calf",  "upperarm", "lowerarm", "ulna"};
  if (s.size() > 1 && (s[0] == 'l' || s[0] == 'r')) {
    const std::string_view rest = std::string_view(s).substr(1);
    for (std::string_view part : kParts) {
      if (rest.starts_with(part)) return s[0] == 'l' ? 1 : -1;
    }
  }
  return 0;
}

bool IsFinger(const std::string& s) {
  return Contains(s, {"thumb", "index", "middle", "mid", "ring", "pinky", "finger", "tip", "end"});
}
bool IsHelper(const std::string& s) { return Contains(s, {"twist", "share", "roll", "end"}); }

int Depth(const Skeleton& sk, int j) {
  int d = 0;
  while (sk.parents[j] >= 0) {
    j = sk.parents[j];
    ++d;
  }
  return d;
}

// Path from `top` (exclusive) down to `bottom` (inclusive), top first; empty if `top` is not an
// ancestor of `bottom`.
std::vector<int> Chain(const Skeleton& sk, int top, int bottom) {
  std::vector<int> path;
  for (int j = bottom; j != top; j = sk.parents[j]) {
    if (j < 0) return {};
    path.push_back(j);
  }
  std::reverse(path.begin(), path.end());
  return path;
}

int CommonAncestor(const Skeleton& sk, int a, int b) {
  std::vector<bool> above(sk.num_joints(), false);
  for (int j = a; j >= 0; j = sk.parents[j]) above[j] = true;
  for (int j = b; j >= 0; j = sk.parents[j]) {
    if (above[j]) return j;
  }
  return -1;
}

// The shallowest joint whose name passes `match` on the given side (0: any side).
int FindByName(const Skeleton& sk, int side, const std::function<bool(const std::string&)>& match) {
  int best = -1;
  int best_depth = 1 << 30;
  for (int j = 0; j < sk.num_joints(); ++j) {
    const std::string s = Normalize(sk.names[j]);
    if (!match(s)) continue;
    if (side != 0 && NameSide(sk.names[j]) != side) continue;
    const int d = Depth(sk, j);
    if (d < best_depth) {
      best = j;
      best_depth = d;
    }
  }
  return best;
}

// First joint of a chain whose name passes `match`, searching from `from` on; -1 if none.
int FirstInChain(const Skeleton& sk, const std::vector<int>& chain, std::size_t from,
                 const std::function<bool(const std::string&)>& match) {
  for (std::size_t i = from; i < chain.size(); ++i) {
    if (match(Normalize(sk.names[chain[i]]))) return chain[i];
  }
  return -1;
}

// Radius [m] of a capsule of length L [m] holding `mass` [kg] at tissue density:
// pi r^2 L + 4/3 pi r^3 = mass / density, solved by Newton from the cylinder guess.
double CapsuleRadius(double mass, double length) {
  const double volume = mass / kTissueDensity;
  double r = length > 1e-6 ? std::sqrt(volume / (kPi * length)) : std::cbrt(volume * 3 / (4 * kPi));
  for (int i = 0; i < 20; ++i) {
    const double f = kPi * r * r * length + 4.0 / 3.0 * kPi * r * r * r - volume;
    const double df = 2 * kPi * r * length + 4 * kPi * r * r;
    r -= f / df;
  }
  return r;
}

struct KeyJoints {
  std::array<int, kNumSegments> joint;
};

Error MappingError(std::string why) {
  return Error{"cannot build the body model", "skeleton", std::move(why)};
}

Result<KeyJoints> FindKeyJoints(const Skeleton& sk, const BodyModelOptions& options) {
  KeyJoints keys;
  keys.joint.fill(-1);
  for (const auto& [segment, name] : options.overrides) {
    const int j = sk.FindJoint(name);
    if (j < 0) {
      return MappingError(
          fmt::format("the mapping names joint '{}' for {}, but the skeleton has "
                      "no such joint",
                      name, SegmentName(segment)));
    }
    keys.joint[static_cast<int>(segment)] = j;
  }
  auto key = [&](Segment s) -> int& { return keys.joint[static_cast<int>(s)]; };

  // the ends of the limbs and the head, by name
  auto hand = [](const std::string& s) {
    return (Contains(s, {"hand", "wrist"})) && !IsFinger(s) && !IsHelper(s);
  };
  auto foot = [](const std::string& s) {
    return Contains(s, {"foot", "ankle"}) && !Contains(s, {"toe", "end", "tip"}) && !IsHelper(s);
  };
  auto head = [](const std::string& s) {
    return Contains(s, {"head"}) && !Contains(s, {"top", "end", "eye", "jaw", "nub"});
  };
  for (auto [segment, side] : {std::pair{Segment::kHandLeft, 1}, {Segment::kHandRight, -1}}) {
    if (key(segment) < 0) key(segment) = FindByName(sk, side, hand);
  }
  for (auto [segment, side] : {std::pair{Segment::kFootLeft, 1}, {Segment::kFootRight, -1}}) {
    if (key(segment) < 0) key(segment) = FindByName(sk, side, foot);
  }
  if (key(Segment::kHead) < 0) key(Segment::kHead) = FindByName(sk, 0, head);
  for (Segment s : {Segment::kHandLeft, Segment::kHandRight, Segment::kFootLeft,
                    Segment::kFootRight, Segment::kHead}) {
    if (key(s) < 0) {
      return MappingError(
          fmt::format("no joint found for the {} (map it in the body mapping)", SegmentName(s)));
    }
  }

  // structure: the pelvis joins the legs and the spine, the thorax joins the arms
  const int head_end = key(Segment::kHead);
  if (key(Segment::kPelvis) < 0) {
    const int legs = CommonAncestor(sk, key(Segment::kFootLeft), key(Segment::kFootRight));
    key(Segment::kPelvis) = CommonAncestor(sk, legs, head_end);
  }
  if (key(Segment::kThorax) < 0) {
    key(Segment::kThorax) = CommonAncestor(sk, key(Segment::kHandLeft), key(Segment::kHandRight));
  }
  const int pelvis = key(Segment::kPelvis);
  const int thorax = key(Segment::kThorax);
  if (pelvis < 0 || thorax < 0 || thorax == pelvis || Chain(sk, pelvis, thorax).empty()) {
    return MappingError("the arms do not join above the legs on one spine");
  }

  // head: the body starts at the base of the neck, the first joint above the thorax
  const std::vector<int> neck = Chain(sk, thorax, head_end);
  if (neck.empty()) return MappingError("the head is not above the thorax");
  if (!options.overrides.contains(Segment::kHead)) key(Segment::kHead) = neck.front();

  // abdomen: the first spine joint above the pelvis, when the thorax is not directly on it
  const std::vector<int> spine = Chain(sk, pelvis, thorax);
  if (key(Segment::kAbdomen) < 0 && spine.size() >= 2) key(Segment::kAbdomen) = spine.front();

  // limbs: chains from the thorax to the hands and from the pelvis to the feet
  auto forearm = [](const std::string& s) {
    return Contains(s, {"forearm", "lowerarm", "elbow", "lowarm", "radius", "ulna"}) &&
           !IsHelper(s);
  };
  auto upper_arm = [](const std::string& s) {
    return Contains(s, {"upperarm", "uparm", "shldr", "arm", "humerus"}) &&
           !Contains(s, {"forearm", "lowerarm", "lowarm"}) && !IsHelper(s);
  };
  auto thigh = [](const std::string& s) {
    return Contains(s, {"thigh", "upleg", "upperleg", "femur"}) && !IsHelper(s);
  };
  auto shank = [](const std::string& s) {
    return Contains(s, {"shin", "calf", "lowerleg", "knee", "leg", "tibia"}) &&
           !Contains(s, {"upleg", "upperleg"}) && !IsHelper(s);
  };
  struct Limb {
    Segment upper, lower, end;
    int top;
    std::function<bool(const std::string&)> upper_name, lower_name;
  };
  const Limb limbs[] = {
      {Segment::kUpperArmLeft, Segment::kForearmLeft, Segment::kHandLeft, thorax, upper_arm,
       forearm},
      {Segment::kUpperArmRight, Segment::kForearmRight, Segment::kHandRight, thorax, upper_arm,
       forearm},
      {Segment::kThighLeft, Segment::kShankLeft, Segment::kFootLeft, pelvis, thigh, shank},
      {Segment::kThighRight, Segment::kShankRight, Segment::kFootRight, pelvis, thigh, shank},
  };
  for (const Limb& limb : limbs) {
    const std::vector<int> chain = Chain(sk, limb.top, key(limb.end));
    if (chain.size() < 3) {
      return MappingError(fmt::format("the {} chain has {} joints; it needs at least 3",
                                      SegmentName(limb.end), chain.size()));
    }
    const std::vector<int> inner(chain.begin(), chain.end() - 1);  // without the hand or foot
    int& upper = key(limb.upper);
    int& lower = key(limb.lower);
    if (upper < 0) upper = FirstInChain(sk, inner, 0, limb.upper_name);
    if (upper < 0) upper = inner[inner.size() - 2];
    const std::size_t upper_at = std::find(chain.begin(), chain.end(), upper) - chain.begin();
    if (lower < 0) lower = FirstInChain(sk, inner, upper_at + 1, limb.lower_name);
    if (lower < 0 && upper_at + 1 < inner.size()) lower = inner[upper_at + 1];
    if (lower < 0 || upper_at + 1 >= chain.size()) {
      return MappingError(fmt::format("no joint between the {} and the {}", SegmentName(limb.upper),
                                      SegmentName(limb.end)));
    }
  }
  return keys;
}

// Feet stand on a box, the sole: from a heel behind the ankle to the toe tip, its bottom at
// world height `sole_z` [m], as wide as a third of the foot's length, up to just below the ankle,
// for the foot's frame at `frame_w` and its toe tip at `toe_w` in a pose where it stands flat.
// A foot too short to tell its forward direction keeps its capsule.
void SetSole(Body& body, const Transform& frame_w, const Vec3& toe_w, double sole_z) {
  const Vec3 ankle = frame_w.translation;
  Vec3 forward(toe_w.x() - ankle.x(), toe_w.y() - ankle.y(), 0);
  const double reach = forward.norm();
  if (reach <= 0.03) return;
  forward /= reach;
  const double height = std::max(0.03, ankle.z() - 0.02 - sole_z);
  const double heel = 0.3 * reach;
  Mat3 axes;
  axes.col(0) = forward;
  axes.col(2) = Vec3::UnitZ();
  axes.col(1) = axes.col(2).cross(axes.col(0));
  const Vec3 center_w =
      Vec3(ankle.x(), ankle.y(), sole_z + 0.5 * height) + forward * (0.5 * (reach - heel));
  body.box = true;
  body.box_center = frame_w.rotation.conjugate() * (center_w - ankle);
  body.box_rotation = (frame_w.rotation.conjugate() * Quat(axes)).normalized();
  body.box_half_extents =
      Vec3(0.5 * (reach + heel), std::max(0.03, 0.17 * (reach + heel)), 0.5 * height);
  body.com = body.box_center;
}

}  // namespace

std::string_view SegmentName(Segment segment) { return kSegmentNames[static_cast<int>(segment)]; }

std::optional<Segment> SegmentFromName(std::string_view name) {
  for (int i = 0; i < kNumSegments; ++i) {
    if (kSegmentNames[i] == name) return static_cast<Segment>(i);
  }
  return std::nullopt;
}

const SegmentTraits& TraitsOf(Segment segment) { return kTraits[static_cast<int>(segment)]; }

Result<BodyModel> BuildBodyModel(const Skeleton& sk, std::span<const Transform> reference_w,
                                 const BodyModelOptions& options) {
  if (!sk.Validate()) return MappingError("the skeleton is inconsistent");
  if (static_cast<int>(reference_w.size()) != sk.num_joints()) {
    return MappingError("the reference pose does not match the skeleton");
  }
  if (!(options.total_mass > 0) || !std::isfinite(options.total_mass)) {
    return MappingError(fmt::format("total mass must be positive, got {}", options.total_mass));
  }
  auto keys = FindKeyJoints(sk, options);
  if (!keys) return keys.error();

  // bodies in skeleton order, so parents come first
  std::vector<int> order;
  for (int s = 0; s < kNumSegments; ++s) {
    if (keys->joint[s] >= 0) order.push_back(s);
  }
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return keys->joint[a] < keys->joint[b]; });
  for (std::size_t i = 1; i < order.size(); ++i) {
    if (keys->joint[order[i]] == keys->joint[order[i - 1]]) {
      return MappingError(fmt::format("joint '{}' is chosen for both {} and {}",
                                      sk.names[keys->joint[order[i]]],
                                      SegmentName(static_cast<Segment>(order[i - 1])),
                                      SegmentName(static_cast<Segment>(order[i]))));
    }
  }

  BodyModel model;
  model.total_mass = options.total_mass;
  model.segment_to_body.fill(-1);
  std::vector<int> joint_body(sk.num_joints(), -1);
  for (int s : order) {
    model.segment_to_body[s] = static_cast<int>(model.bodies.size());
    joint_body[keys->joint[s]] = model.segment_to_body[s];
    Body body;
    body.segment = static_cast<Segment>(s);
    body.name = std::string(SegmentName(body.segment));
    body.joint = keys->joint[s];
    model.bodies.push_back(std::move(body));
  }
  if (model.bodies.front().segment != Segment::kPelvis) {
    return MappingError("the pelvis must be above every other segment");
  }

  // every other joint rides on the body above it; joints above the pelvis ride on none
  const int pelvis_joint = model.bodies[0].joint;
  for (int j = 0; j < sk.num_joints(); ++j) {
    if (joint_body[j] >= 0 || j == pelvis_joint) continue;
    const int p = sk.parents[j];
    joint_body[j] = p < 0 ? -1 : joint_body[p];
  }
  // a joint above the pelvis took -1 from its parent; one beside it would too, which is right:
  // nothing below the pelvis is missed because the pelvis is marked before its descendants
  model.joint_to_body = joint_body;
  for (int j = 0; j < sk.num_joints(); ++j) {
    if (joint_body[j] >= 0) model.bodies[joint_body[j]].merged_joints.push_back(j);
  }
  for (Body& body : model.bodies) {
    const int p = sk.parents[body.joint];
    body.parent = (&body == &model.bodies[0] || p < 0) ? -1 : joint_body[p];
    if (&body != &model.bodies[0] && body.parent < 0) {
      return MappingError(fmt::format("segment {} is not below the pelvis", body.name));
    }
  }

  // geometry from the reference pose, in each body's frame (the frame of its joint), so merged
  // joints count as they stand there and joint ranges are measured from a standing pose, not from
  // a rest pose that may lie down or hold its bones along one axis (Bandai Namco's rigs do)
  auto world_of = [&](Segment s) {
    return reference_w[keys->joint[static_cast<int>(s)]].translation;
  };
  auto has = [&](Segment s) { return keys->joint[static_cast<int>(s)] >= 0; };
  auto local = [&](const Body& body, const Vec3& p_w) {
    const Transform& frame = reference_w[body.joint];
    return Vec3(frame.rotation.conjugate() * (p_w - frame.translation));
  };
  // the farthest point (joint or end site) a body carries, from its origin
  auto farthest = [&](const Body& body) {
    Vec3 best = Vec3::Zero();
    for (int j : body.merged_joints) {
      std::vector<Vec3> points = {reference_w[j].translation};
      if (sk.end_sites[j]) points.push_back(reference_w[j].Apply(*sk.end_sites[j]));
      for (const Vec3& p : points) {
        const Vec3 d = local(body, p);
        if (d.norm() > best.norm()) best = d;
      }
    }
    return best;
  };
  for (Body& body : model.bodies) {
    const SegmentTraits& traits = TraitsOf(body.segment);
    body.kind = traits.joint;
    if (body.kind == BodyJointKind::kHinge && !options.hinge_knees_and_elbows) {
      body.kind = BodyJointKind::kBall;
    }
    body.range = traits.range;
    body.hinge_min = -0.35;  // from the reference pose, which may be a little flexed
    body.strength = traits.strength * options.total_mass / 70.0;
    body.mass = traits.mass_fraction * options.total_mass;
    if (body.parent >= 0) {
      const Transform& parent = reference_w[model.bodies[body.parent].joint];
      const Transform& self = reference_w[body.joint];
      body.position_in_parent =
          parent.rotation.conjugate() * (self.translation - parent.translation);
      body.rotation_in_parent = (parent.rotation.conjugate() * self.rotation).normalized();
    }
    Vec3 from = Vec3::Zero();
    Vec3 to;
    switch (body.segment) {
      case Segment::kPelvis:
        // across the hips, where the pelvis is widest
        from = local(body, world_of(Segment::kThighLeft));
        to = local(body, world_of(Segment::kThighRight));
        break;
      case Segment::kAbdomen:
        to = local(body, world_of(Segment::kThorax));
        break;
      case Segment::kThorax:
        to = local(body, world_of(Segment::kHead));
        break;
      case Segment::kUpperArmLeft:
        to = local(body, world_of(Segment::kForearmLeft));
        break;
      case Segment::kUpperArmRight:
        to = local(body, world_of(Segment::kForearmRight));
        break;
      case Segment::kForearmLeft:
        to = local(body, world_of(Segment::kHandLeft));
        break;
      case Segment::kForearmRight:
        to = local(body, world_of(Segment::kHandRight));
        break;
      case Segment::kThighLeft:
        to = local(body, world_of(Segment::kShankLeft));
        break;
      case Segment::kThighRight:
        to = local(body, world_of(Segment::kShankRight));
        break;
      case Segment::kShankLeft:
        to = local(body, world_of(Segment::kFootLeft));
        break;
      case Segment::kShankRight:
        to = local(body, world_of(Segment::kFootRight));
        break;
      default:
        to = farthest(body);
        break;
    }
    const double length = (to - from).norm();
    double radius = CapsuleRadius(body.mass, length);
    // keep neighbours from overlapping at rest: a limb is at most a quarter as thick as long,
    // the pelvis and trunk at most half
    const bool trunk = body.segment <= Segment::kThorax;
    radius = std::clamp(radius, 0.02, std::max(0.02, length * (trunk ? 0.5 : 0.25)));
    // leave room for the capsule's end caps: shorten the axis by the radius at the distal end
    // so that a limb's capsule ends where its child's begins
    Vec3 axis = to - from;
    if (!trunk && axis.norm() > 2 * radius) axis *= (axis.norm() - radius) / axis.norm();
    body.capsule_from = from;
    body.capsule_to = from + axis;
    body.radius = radius;
    body.com = 0.5 * (body.capsule_from + body.capsule_to);
    if (body.segment == Segment::kFootLeft || body.segment == Segment::kFootRight) {
      const Transform& frame = reference_w[body.joint];
      SetSole(body, frame, frame.Apply(to), frame.Apply(to).z() - 0.015);
    }
  }
  // a rig without a separate abdomen gives its mass to the thorax
  if (!has(Segment::kAbdomen)) {
    Body& thorax = model.bodies[model.segment_to_body[static_cast<int>(Segment::kThorax)]];
    thorax.mass += TraitsOf(Segment::kAbdomen).mass_fraction * options.total_mass;
  }

  // hinge axes and flexion sign from the reference pose, which stands upright
  const Vec3 left_w = (reference_w[keys->joint[static_cast<int>(Segment::kThighLeft)]].translation -
                       reference_w[keys->joint[static_cast<int>(Segment::kThighRight)]].translation)
                          .normalized();
  for (Body& body : model.bodies) {
    if (body.kind != BodyJointKind::kHinge) continue;
    const bool knee = body.segment == Segment::kShankLeft || body.segment == Segment::kShankRight;
    const Segment end =
        knee ? (body.segment == Segment::kShankLeft ? Segment::kFootLeft : Segment::kFootRight)
             : (body.segment == Segment::kForearmLeft ? Segment::kHandLeft : Segment::kHandRight);
    const Transform& joint_w = reference_w[body.joint];
    const Transform& parent_w = reference_w[model.bodies[body.parent].joint];
    const Vec3 lower =
        (reference_w[keys->joint[static_cast<int>(end)]].translation - joint_w.translation)
            .normalized();
    const Vec3 upper = (joint_w.translation - parent_w.translation).normalized();
    // forward: where the body faces, perpendicular to the hips' line and to up
    const Vec3 forward = left_w.cross(Vec3::UnitZ()).normalized();
    const Vec3 bend = upper.cross(lower);
    Vec3 axis_w = left_w;
    if (!knee && bend.norm() > std::sin(15 * kDeg)) {
      // a bent elbow shows its own axis, and turning about upper x lower folds it further
      axis_w = bend.normalized();
    } else {
      // flexion moves a foot backwards and a hand forwards
      const double moves_forward = axis_w.cross(lower).dot(forward);
      if (knee ? moves_forward > 0 : moves_forward < 0) axis_w = -axis_w;
    }
    body.hinge_axis = (joint_w.rotation.conjugate() * axis_w).normalized();
  }
  return model;
}

namespace {

// Each foot's sole from the frame the foot rests flattest in, the frame in which all of it is
// slowest while within 5 cm of the lowest any foot gets (mid-stance), instead of from the reference
// pose, whose foot may be in swing or pasted in: a sole built under a pitched foot stands on its
// heel or toe. A foot that never rests keeps the reference pose's sole.
void PlaceSoles(BodyModel& model, const Motion& motion) {
  const std::vector<Transform> world = ForwardKinematicsClip(motion);
  const int n = motion.num_frames;
  const std::size_t nj = motion.num_joints();
  internal::FootTrack tracks[2];
  double lowest = std::numeric_limits<double>::infinity();
  for (int side = 0; side < 2; ++side) {
    const Body& foot = model.body(side == 0 ? Segment::kFootLeft : Segment::kFootRight);
    tracks[side] = internal::TrackFoot(motion.skeleton, foot, world, n, motion.frame_rate);
    for (int f = 0; f < n; ++f) {
      // a 3-frame median, so that a single glitched frame does not set the level
      double w[3] = {tracks[side].lowest[std::max(f - 1, 0)], tracks[side].lowest[f],
                     tracks[side].lowest[std::min(f + 1, n - 1)]};
      std::sort(w, w + 3);
      lowest = std::min(lowest, w[1]);
    }
  }
  for (int side = 0; side < 2; ++side) {
    Body& foot = model.bodies[model.segment_to_body[static_cast<int>(
        side == 0 ? Segment::kFootLeft : Segment::kFootRight)]];
    const internal::FootTrack& track = tracks[side];
    int best = -1;
    for (int f = 0; f < n; ++f) {
      if (track.lowest[f] > lowest + 0.05 || !(track.fastest[f] < 0.3)) continue;
      if (best < 0 || track.fastest[f] < track.fastest[best]) best = f;
    }
    if (best < 0) continue;
    // the toe tip: the point the foot carries farthest ahead of the ankle, along the floor
    const Transform& frame = world[best * nj + foot.joint];
    Vec3 toe = frame.translation;
    double reach = 0;
    for (int j : foot.merged_joints) {
      const Transform& t = world[best * nj + j];
      for (const Vec3& p :
           {t.translation, motion.skeleton.end_sites[j] ? t.Apply(*motion.skeleton.end_sites[j])
                                                        : t.translation}) {
        const double d = Vec3(p - frame.translation).head<2>().norm();
        if (d > reach) {
          reach = d;
          toe = p;
        }
      }
    }
    SetSole(foot, frame, toe, track.lowest[best] - 0.015);
  }
}

}  // namespace

Result<BodyModel> BuildBodyModel(const Motion& motion, const BodyModelOptions& options) {
  if (motion.num_frames < 1) return MappingError("the motion has no frames");
  const std::vector<Transform> reference = ForwardKinematics(motion.skeleton, motion.frame(0));
  auto model = BuildBodyModel(motion.skeleton, reference, options);
  if (!model) return model;
  // hinge axes: the principal direction of the joint's rotation vectors over the clip (not
  // centred: rest is the zero angle), signed so that the clip's mean angle is positive
  const int step = std::max(1, motion.num_frames / 400);
  // forward kinematics of the sampled frames once, for every joint fit below
  std::vector<std::vector<Transform>> frames;
  for (int f = 0; f < motion.num_frames; f += step) {
    frames.push_back(ForwardKinematics(motion.skeleton, motion.frame(f)));
  }
  // the joint's rotation away from the reference pose, where its angle is zero
  const auto relative_at = [&](const Body& body, const std::vector<Transform>& world) {
    return Quat(body.rotation_in_parent.conjugate() *
                world[model->bodies[body.parent].joint].rotation.conjugate() *
                world[body.joint].rotation);
  };
  for (Body& body : model->bodies) {
    if (body.kind == BodyJointKind::kBall) {
      // a ball joint's cone holds every angle the clip reaches (rigs differ in what their
      // reference pose calls zero, so the anatomical default alone can cut a capture short)
      for (const auto& world : frames) {
        const double angle = QuatToRotationVector(relative_at(body, world)).norm();
        body.range = std::min(kPi, std::max(body.range, angle + 0.1));
      }
      continue;
    }
    if (body.kind != BodyJointKind::kHinge) continue;
    Mat3 scatter = Mat3::Zero();
    std::vector<Vec3> samples;
    for (const auto& world : frames) {
      const Vec3 v = QuatToRotationVector(relative_at(body, world));
      scatter += v * v.transpose();
      samples.push_back(v);
    }
    Eigen::SelfAdjointEigenSolver<Mat3> eigen(scatter);
    const Vec3 axis = eigen.eigenvectors().col(2);
    // a joint that hardly moves keeps the geometric axis
    if (!(eigen.eigenvalues()(2) > 1e-4 * static_cast<double>(samples.size()))) continue;
    double mean = 0;
    for (const Vec3& v : samples) mean += v.dot(axis);
    body.hinge_axis = mean >= 0 ? axis : Vec3(-axis);
    // the angle at which the limb is straight (this body's capsule continues its parent's
    // bone) is the anatomical zero: flexion runs from there, so the range does not depend on
    // how bent the reference pose happens to be (a fighting stance, a crouch)
    const Body& parent = model->bodies[body.parent];
    const Vec3 bone_in_parent = body.position_in_parent.normalized();
    const Vec3 wanted = body.rotation_in_parent.conjugate() * bone_in_parent;  // in child frame
    const Vec3 along = (body.capsule_to - body.capsule_from).normalized();
    const Vec3 a = body.hinge_axis;
    const Vec3 d_perp = along - along.dot(a) * a;
    const Vec3 w_perp = wanted - wanted.dot(a) * a;
    double straight = 0;
    if (d_perp.norm() > 1e-6 && w_perp.norm() > 1e-6 && parent.kind != BodyJointKind::kFree) {
      // R(a, straight) d = wanted, within the plane the hinge turns in
      straight = std::atan2(d_perp.cross(w_perp).dot(a), d_perp.dot(w_perp));
    }
    // flexion is the side of straight the clip spends its time on
    double mean_angle = 0;
    for (const Vec3& v : samples) mean_angle += v.dot(a) / static_cast<double>(samples.size());
    if (mean_angle < straight) {
      body.hinge_axis = -body.hinge_axis;
      straight = -straight;
    }
    double lo = straight - 0.15;
    double hi = straight + body.range;
    for (const Vec3& v : samples) {
      lo = std::min(lo, v.dot(body.hinge_axis) - 0.05);
      hi = std::max(hi, v.dot(body.hinge_axis) + 0.05);
    }
    body.hinge_min = lo;
    body.range = hi;
  }
  PlaceSoles(*model, motion);
  return model;
}

std::vector<Transform> BodyTransforms(const BodyModel& model, std::span<const Transform> joints_w) {
  std::vector<Transform> out(model.bodies.size());
  for (std::size_t b = 0; b < model.bodies.size(); ++b) out[b] = joints_w[model.bodies[b].joint];
  return out;
}

double StandingPelvisHeight(const BodyModel& model) {
  std::vector<Transform> frame(model.bodies.size());
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    const Body& body = model.bodies[b];
    frame[b] = frame[body.parent] * Transform{body.rotation_in_parent, body.position_in_parent};
  }
  // a rig's zero pose need not stand along its Z (Bandai's lies along -X, a knee bent): the pose
  // is measured along the way from the pelvis to its feet, where its longer leg reaches
  Vec3 down = -Vec3::UnitZ();
  const int feet[2] = {model.segment_to_body[static_cast<int>(Segment::kFootLeft)],
                       model.segment_to_body[static_cast<int>(Segment::kFootRight)]};
  if (feet[0] > 0 && feet[1] > 0) {
    const Vec3 mid = 0.5 * (frame[feet[0]].translation + frame[feet[1]].translation);
    if (mid.norm() > 1e-6) down = mid.normalized();
  }
  const Transform turn{Quat::FromTwoVectors(down, -Vec3::UnitZ()), Vec3::Zero()};
  double lowest = 0;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    lowest = std::min(lowest, LowestPoint(model.bodies[b], turn * frame[b]));
  }
  return -lowest;
}

Vec3 CenterOfMass(const BodyModel& model, std::span<const Transform> joints_w) {
  Vec3 sum = Vec3::Zero();
  double mass = 0;
  for (const Body& body : model.bodies) {
    sum += body.mass * joints_w[body.joint].Apply(body.com);
    mass += body.mass;
  }
  return mass > 0 ? Vec3(sum / mass) : Vec3::Zero();
}

}  // namespace tandem::anim

namespace tandem::anim {

double LowestPoint(const Body& body, const Transform& frame_w) {
  double z = std::numeric_limits<double>::infinity();
  if (body.box) {
    const Quat r = frame_w.rotation * body.box_rotation;
    const Vec3 c = frame_w.Apply(body.box_center);
    for (int i = 0; i < 8; ++i) {
      const Vec3 corner(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
      z = std::min(z, (c + r * corner.cwiseProduct(body.box_half_extents)).z());
    }
    return z;
  }
  for (const Vec3& p : {body.capsule_from, body.capsule_to}) {
    z = std::min(z, frame_w.Apply(p).z() - body.radius);
  }
  return z;
}

double EstimateFloorHeight(const BodyModel& model, const Motion& motion) {
  if (motion.num_frames == 0) return 0;
  std::vector<double> lowest(motion.num_frames);
  std::vector<Transform> world(motion.num_joints());
  const auto t = motion.translation_frames();
  const auto r = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    ForwardKinematics(motion.skeleton, t[f], r[f], world);
    lowest[f] = std::min(
        LowestPoint(model.body(Segment::kFootLeft), world[model.body(Segment::kFootLeft).joint]),
        LowestPoint(model.body(Segment::kFootRight), world[model.body(Segment::kFootRight).joint]));
  }
  // the lowest the feet ever go, after a 3-frame median so that a single glitched frame does not
  // decide: then no target frame puts a foot into the ground, which the contact would answer
  // with a kick
  double floor = std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f < lowest.size(); ++f) {
    double w[3] = {lowest[f > 0 ? f - 1 : f], lowest[f], lowest[f + 1 < lowest.size() ? f + 1 : f]};
    std::sort(w, w + 3);
    floor = std::min(floor, w[1]);
  }
  return floor;
}

}  // namespace tandem::anim

namespace tandem::anim {

Pose PoseFromBodies(const BodyModel& model, const Skeleton& skeleton,
                    std::span<const Transform> bodies_w, const Pose& reference) {
  Pose pose = reference;
  std::vector<Transform> world(skeleton.num_joints());
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const int p = skeleton.parents[j];
    const Transform parent = p < 0 ? Transform::Identity() : world[p];
    const int b = model.joint_to_body[j];
    if (b >= 0 && model.bodies[b].joint == j) {
      world[j] = bodies_w[b];
      const Transform local = parent.Inverse() * bodies_w[b];
      pose.rotations[j] = local.rotation.normalized();
      if (b == 0) pose.translations[j] = local.translation;
    } else {
      world[j] = parent * Transform{pose.rotations[j], pose.translations[j]};
    }
  }
  return pose;
}

}  // namespace tandem::anim

namespace tandem::anim {

int LeadingPoseFrames(const Motion& motion) {
  const int n = motion.num_frames;
  if (n < 4) return 0;
  // largest joint speed [m/s] from each frame to the next, over the first 1.5 s
  const std::size_t nj = motion.num_joints();
  const int horizon = std::min(n - 1, static_cast<int>(std::ceil(1.5 * motion.frame_rate)) + 1);
  std::vector<Transform> a(nj), b(nj);
  const auto t = motion.translation_frames();
  const auto r = motion.rotation_frames();
  std::vector<double> speed(horizon, 0.0);
  ForwardKinematics(motion.skeleton, t[0], r[0], a);
  for (int f = 0; f < horizon; ++f) {
    ForwardKinematics(motion.skeleton, t[f + 1], r[f + 1], b);
    for (std::size_t j = 0; j < nj; ++j) {
      speed[f] = std::max(speed[f], (b[j].translation - a[j].translation).norm());
    }
    speed[f] *= motion.frame_rate;
    std::swap(a, b);
  }
  // what the motion itself does: the 95th percentile after the first 0.5 s (or after the first
  // few frames of a shorter clip), which a lead-in of a few frames cannot move
  const int max_leading = std::clamp(static_cast<int>(0.25 * motion.frame_rate), 1, horizon / 2);
  const int settled =
      std::clamp(static_cast<int>(0.5 * motion.frame_rate), max_leading, horizon - 1);
  std::vector<double> after(speed.begin() + settled, speed.end());
  std::nth_element(after.begin(), after.begin() + after.size() * 95 / 100, after.end());
  const double typical = after[after.size() * 95 / 100];
  std::nth_element(after.begin(), after.begin() + after.size() / 2, after.end());
  const double median = after[after.size() / 2];
  // a pasted pose: the first frame is left with a jump of some joint of over 5 cm in a frame and
  // 3x what the motion after it does (a run's feet reach 9 m/s, a CMU lead-in 26 to 38 m/s)
  if (!(speed[0] > 0.05 * motion.frame_rate && speed[0] > 3 * typical)) return 0;
  // then the lead-in: converters ease from the pasted pose into the motion over a few frames
  // (the CMU Daz-friendly release over four at 120 fps, at up to 36 m/s), speeding up, then
  // slowing; it ends where the motion is no faster than half again its own median (a capture
  // that starts standing still slows to its stillness, one that starts walking to its gait) or,
  // once slowing, speeds up again (the motion itself going on)
  int leading = 1;
  bool slowing = false;
  while (leading < max_leading && speed[leading] > 1.5 * std::max(median, 0.5)) {
    if (slowing && speed[leading] > 1.2 * speed[leading - 1]) break;
    slowing = slowing || speed[leading] < speed[leading - 1];
    ++leading;
  }
  return leading;
}

}  // namespace tandem::anim
