#include "scene_setup.h"

#include <algorithm>
#include <limits>

#include "character.h"

namespace tandem::apps {
namespace {

physics::Shape ShapeOf(const std::string& s) {
  return s == "box"       ? physics::Shape::kBox
         : s == "capsule" ? physics::Shape::kCapsule
                          : physics::Shape::kSphere;
}

// The KD parameters a scene asks for.
control::KdParams KdFromScene(const io::SceneKd& s, const anim::BodyModel& body) {
  control::KdParams kd;
  kd.fixed_y = s.y;
  kd.support.alpha = s.alpha;
  kd.support.airborne = s.airborne == "from_root" ? control::AirborneRule::kFromRoot
                                                  : control::AirborneRule::kPureDynamic;
  kd.k_p = s.kp;
  kd.d_p = s.dp;
  kd.max_force = s.max_force;
  kd.saturation_s = s.saturation_s;
  const auto form =
      s.saturation == "paper" ? control::SaturationForm::kPaper : control::SaturationForm::kBounded;
  const auto damping = s.damping == "absolute" ? control::DampingMode::kAbsoluteVelocity
                                               : control::DampingMode::kVelocityError;
  kd.servo.form = form;
  kd.servo.damping = damping;
  kd.tracker.form = form;
  kd.tracker.damping = damping;
  if (s.kq) kd.tracker.k_q = *s.kq;
  if (s.dq) kd.tracker.d_q = *s.dq;
  kd.tracker_kind =
      s.tracker == "stable_pd" ? control::TrackerKind::kStablePd : control::TrackerKind::kPd;
  kd.strength_scale = s.strength_scale;
  kd.hit_response.enabled = s.hit_response;
  if (s.hit_relaxed_gain) kd.hit_response.relaxed_gain = *s.hit_relaxed_gain;
  if (s.hit_recovery_time) kd.hit_response.recovery_time = *s.hit_recovery_time;
  if (!s.y_overrides.empty()) {
    kd.y_overrides.assign(body.num_bodies(), std::numeric_limits<double>::quiet_NaN());
    for (const auto& [segment, y] : s.y_overrides) {
      const auto seg = anim::SegmentFromName(segment);
      if (!seg) continue;  // the scene parser already refused unknown names
      const int b = body.segment_to_body[static_cast<int>(*seg)];
      if (b >= 0) kd.y_overrides[b] = y;
    }
  }
  return kd;
}

}  // namespace

Result<SceneSimulation> BuildSimulationSpec(const io::Scene& scene) {
  // characters: capture, body model, placement in the world
  SceneSimulation out;
  control::SimulationSpec& spec = out.spec;
  spec = control::SimulationSpec{.timestep = scene.timestep,
                                 .gravity = scene.gravity,
                                 .ground_friction = scene.ground_friction};
  for (const io::SceneCharacter& c : scene.characters) {
    CharacterArgs ca{
        .mass = c.mass, .scale = c.scale.value_or(0), .yaw = c.yaw, .offset = c.offset};
    if (c.mapping) ca.mapping = c.mapping->string();
    auto loaded = LoadCharacter(c.name, c.motion.string(), ca);
    if (!loaded) return loaded.error();
    control::CharacterSetup setup = std::move(loaded->setup);
    setup.start = c.start;
    setup.loop = c.loop;
    setup.controller =
        c.controller == io::SceneController::kKinematic ? control::ControllerKind::kKinematic
        : c.controller == io::SceneController::kRagdoll ? control::ControllerKind::kRagdoll
                                                        : control::ControllerKind::kKd;
    setup.kd = KdFromScene(c.kd, setup.body);
    out.file_scales.push_back(loaded->file_scale);
    // a performer's frames land where the scene puts the capture: floor to z = 0, then the turn
    // and the offset (control::PlaceMotion)
    out.placements.push_back(Transform{Quat(Eigen::AngleAxisd(c.yaw, Vec3::UnitZ())), c.offset} *
                             Transform{Quat::Identity(), Vec3(0, 0, -loaded->floor_height)});
    spec.characters.push_back(std::move(setup));
  }
  // objects and their launches; aimed ones are resolved by the simulation when due
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const io::SceneObject& so = scene.objects[o];
    physics::ObjectSpec os{.name = so.name,
                           .shape = ShapeOf(so.shape),
                           .mass = so.mass,
                           .dynamic = so.dynamic,
                           .pose = Transform{RotationVectorToQuat(so.rotation), so.position},
                           .velocity = so.velocity,
                           .friction = std::max(so.friction, 1e-6)};
    os.size = so.shape == "box"       ? so.half_extents
              : so.shape == "capsule" ? Vec3(so.radius, so.half_length, 0)
                                      : Vec3(so.radius, 0, 0);
    for (const io::SceneLaunch& l : so.launches) {
      if (l.target) {
        const auto colon = l.target->find(':');
        const std::string who = l.target->substr(0, colon);
        control::AimedLaunch a{
            .object = static_cast<int>(o), .time = l.time, .from = l.from, .speed = l.speed};
        for (std::size_t c = 0; c < scene.characters.size(); ++c) {
          if (scene.characters[c].name == who) a.character = static_cast<int>(c);
        }
        if (auto seg = anim::SegmentFromName(l.target->substr(colon + 1))) a.segment = *seg;
        spec.aimed_launches.push_back(a);
      } else {
        os.launches.push_back({l.time, *l.position, *l.velocity});
      }
    }
    spec.objects.push_back(std::move(os));
  }

  return out;
}

}  // namespace tandem::apps
