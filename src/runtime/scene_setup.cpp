#include "tandem/runtime/scene_setup.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

#include "tandem/anim/floor.h"
#include "tandem/anim/kinematics.h"
#include "tandem/anim/retarget.h"
#include "tandem/anim/sampling.h"
#include "tandem/control/ls_stream.h"
#include "tandem/io/bvh.h"
#include "tandem/io/clip_sets.h"
#include "tandem/io/file.h"
#include "tandem/recognition/model_json.h"
#include "tandem/runtime/character.h"

namespace tandem::runtime {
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
  kd.support.airborne = s.airborne == "pure_dynamic" ? control::AirborneRule::kPureDynamic
                                                     : control::AirborneRule::kFromRoot;
  // "hold": the virtual support for as long as the character is airborne
  if (s.airborne == "hold") kd.max_unsupported_time = std::numeric_limits<double>::infinity();
  if (s.max_unsupported) kd.max_unsupported_time = *s.max_unsupported;
  kd.through_supports = s.through_supports;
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

// [rad] Where a pose's hips face: a quarter turn from the left-hip -> right-hip line.
double FacingYaw(const anim::BodyModel& body, std::span<const Transform> world) {
  const Vec3 left = world[body.body(anim::Segment::kThighLeft).joint].translation -
                    world[body.body(anim::Segment::kThighRight).joint].translation;
  const Vec3 forward = Vec3(left.x(), left.y(), 0).cross(Vec3::UnitZ());
  return std::atan2(forward.y(), forward.x());
}

// [s] The first scene time at which the simulation plays motion time m of the character's motion
// (control::Simulation::MotionTime, start + t, inverted on its first pass). A frame before
// `start` is played a loop later, or never without a loop (0 then: the first target is still
// interpolated from it). The motion is composed once, so a looping or held motion repeats the
// grip states of the first time each frame is played.
double FirstSceneTime(const control::CharacterSetup& setup, double m) {
  const double t = m - setup.start;
  if (t >= 0) return t;
  const double duration = setup.motion.duration();
  if (!setup.loop || duration <= 0) return 0;
  return t + std::ceil(-t / duration) * duration;
}

// An LS policy's example as the scene chose it.
struct BuiltLs {
  control::LsPolicySpec spec;
  double part_start = 0;  // [s] clip time of the example part's first frame (its clock's 0)
  std::string action;     // the [[action]]'s name with `actions`, else the scene's `action`
};

// [character.ls]: the example retargeted onto the character, placed in the world, with its
// constraints on the example's clock. `path` is "character[i].ls" for errors.
Result<BuiltLs> BuildLs(const io::SceneLs& ls, const control::CharacterSetup& setup,
                        const std::string& path) {
  const std::string what = "cannot set up the LS policy";
  // the example: an action of an ACTIONS.toml, or a clip
  std::filesystem::path clip;
  std::optional<double> start = ls.start, end = ls.end;
  std::vector<io::ExampleConstraint> constraints;
  std::string source = path;
  std::string action_name = ls.action;
  if (ls.actions) {
    auto set = io::ReadActionSet(*ls.actions);
    if (!set) return set.error();
    const io::ClipSegmentSpec* action = nullptr;
    for (const io::ClipSegmentSpec& a : *set) {
      if (ls.action.empty() || a.label == ls.action) {
        action = &a;
        break;
      }
    }
    if (!action) {
      std::string names;
      for (const io::ClipSegmentSpec& a : *set) names += (names.empty() ? "" : ", ") + a.label;
      return Error{what, ls.action_where.empty() ? path + ".action" : ls.action_where,
                   fmt::format("{}.action: no action '{}' in {} (it has: {})", path, ls.action,
                               ls.actions->string(), names)};
    }
    clip = action->clip;
    action_name = action->label;
    start = action->start;
    end = action->end;
    constraints = action->constraints;
    source = action->where;
  } else {
    clip = *ls.example;
  }
  constraints.insert(constraints.end(), ls.constraints.begin(), ls.constraints.end());
  auto bvh = io::ReadBvh(clip);
  if (!bvh) return bvh.error();
  const anim::Motion& capture = bvh->motion;
  // the part: start/end, else the whole clip after a pasted-on T-pose
  const double part_start = start.value_or(anim::LeadingPoseFrames(capture) / capture.frame_rate);
  const double part_end = end.value_or(capture.duration());
  if (!(part_start < capture.duration()) || !(part_end > part_start)) {
    return Error{what, source,
                 fmt::format("the example part {}..{} s is not inside {} ({:.2f} s long)",
                             part_start, part_end, clip.string(), capture.duration())};
  }
  const anim::Motion part = anim::ExtractRange(capture, part_start, part_end);
  auto source_body = anim::BuildBodyModel(capture);
  if (!source_body) {
    Error e = source_body.error();
    e.where = clip.string();
    return e;
  }
  control::LsPolicySpec spec;
  spec.body = setup.body;
  spec.skeleton = setup.motion.skeleton;
  spec.reference = setup.motion.frame(0);
  spec.example = anim::RetargetMotion(part, *source_body, spec.skeleton, spec.body, spec.reference);
  spec.loop = ls.loop;
  spec.effectors = ls.effectors;
  spec.halflife = ls.halflife;
  spec.jump_halflife = ls.jump_halflife;
  spec.touch_halflife = ls.touch_halflife;
  spec.root_from_example = ls.root == "example";
  spec.ik.max_iterations = ls.repair_iterations;
  if (ls.performer_constrained) {
    std::vector<std::uint8_t> forced(ls.effectors.size(), 0);
    for (std::size_t e = 0; e < ls.effectors.size(); ++e) {
      forced[e] = std::find(ls.performer_constrained->begin(), ls.performer_constrained->end(),
                            ls.effectors[e]) != ls.performer_constrained->end();
    }
    spec.performer_constrained = std::move(forced);
  }
  // constraints on the example's clock (0 at the part's start)
  const double length = part_end - part_start;
  for (const io::ExampleConstraint& c : constraints) {
    if (std::find(ls.effectors.begin(), ls.effectors.end(), c.effector) == ls.effectors.end()) {
      return Error{what, c.where,
                   fmt::format("the constraint's effector {} is not in {}.effectors",
                               anim::SegmentName(c.effector), path)};
    }
    control::LsConstraint lc{
        .effector = c.effector, .start = 0, .end = length, .target_w = c.target_w};
    if (c.phase_begin) {
      lc.start = *c.phase_begin * length;
      lc.end = *c.phase_end * length;
    } else {
      if (c.start) lc.start = *c.start - part_start;
      if (c.end) lc.end = *c.end - part_start;
    }
    if (lc.start < -1e-9 || lc.end > length + 1e-9 || !(lc.end > lc.start)) {
      return Error{what, c.where,
                   fmt::format("the constraint's time range is not inside the example part "
                               "{}..{} s",
                               part_start, part_end)};
    }
    lc.start = std::max(lc.start, 0.0);
    lc.end = std::min(lc.end, length);
    spec.constraints.push_back(lc);
  }
  // placement: the example faces where the performer faces at its first frame, then either its
  // first world-point constraint's effector is on that point when the constraint begins, or it
  // stands on the floor under the performer
  const auto performer_w = anim::ForwardKinematics(spec.skeleton, spec.reference);
  auto example_w = anim::ForwardKinematics(spec.skeleton, spec.example.frame(0));
  const Vec3 pivot = example_w[spec.body.bodies[0].joint].translation;
  const double turn = FacingYaw(spec.body, performer_w) - FacingYaw(spec.body, example_w);
  const Quat yaw(Eigen::AngleAxisd(turn, Vec3::UnitZ()));
  anim::MoveMotion(spec.example, Transform{yaw, pivot - yaw * pivot});
  const auto anchor = std::find_if(spec.constraints.begin(), spec.constraints.end(),
                                   [](const control::LsConstraint& c) { return c.target_w; });
  if (anchor != spec.constraints.end()) {
    const int joint = spec.body.body(anchor->effector).joint;
    const auto at_w =
        anim::ForwardKinematics(spec.skeleton, anim::SampleMotion(spec.example, anchor->start));
    anim::MoveMotion(spec.example,
                     Transform{Quat::Identity(), *anchor->target_w - at_w[joint].translation});
  } else {
    example_w = anim::ForwardKinematics(spec.skeleton, spec.example.frame(0));
    const Vec3 shift = performer_w[spec.body.bodies[0].joint].translation -
                       example_w[spec.body.bodies[0].joint].translation;
    const double floor = anim::EstimateFloorHeight(spec.body, spec.example);
    anim::MoveMotion(spec.example, Transform{Quat::Identity(), Vec3(shift.x(), shift.y(), -floor)});
  }
  return BuiltLs{std::move(spec), part_start, std::move(action_name)};
}

// `recognizer` of [character.ls]: the model, read and checked, and the action it follows, with
// the example part's start as the clock's 0. Errors name the key's file:line:column.
Result<recognition::PhaseFollowerSpec> LoadFollower(const io::SceneLs& ls, const BuiltLs& built,
                                                    const std::string& path) {
  const std::string what = "cannot set up the LS policy";
  const std::string model_file = ls.recognizer->string();
  auto text = io::ReadFile(*ls.recognizer, recognition::kMaxModelFileBytes);
  if (!text) {
    return Error{what, ls.recognizer_where,
                 fmt::format("{}.recognizer: cannot read the model {}: {}", path, model_file,
                             text.error().why)};
  }
  auto model = recognition::ModelFromJson(*text, model_file);
  if (!model) {
    return Error{what, ls.recognizer_where,
                 fmt::format("{}.recognizer: {} is not a recognizer model (`tandem recognize "
                             "train` writes one): {}: {}",
                             path, model_file, model.error().where, model.error().why)};
  }
  if (auto check = recognition::Recognizer::Create(*model); !check) {
    return Error{what, ls.recognizer_where,
                 fmt::format("{}.recognizer: {} is not a usable recognizer model: {}: {}", path,
                             model_file, check.error().where, check.error().why)};
  }
  if (recognition::FindAction(*model, built.action) < 0) {
    return Error{what, ls.action_where.empty() ? ls.recognizer_where : ls.action_where,
                 fmt::format("{}.action: no action '{}' in the model {} (it has: {})", path,
                             built.action, model_file, recognition::ActionNames(*model))};
  }
  recognition::PhaseFollowerSpec follow{.model = std::move(*model),
                                        .action = built.action,
                                        .floor = 0.0,  // the performer is placed on z = 0
                                        .clock_origin = built.part_start};
  follow.clock.fallback_rate = ls.unrecognized == "hold" ? 0.0 : 1.0;
  return follow;
}

}  // namespace

namespace {

// A controller's clip made a motion of the character: its pasted-on lead-in dropped, retargeted
// through the body model when it is of another skeleton (anim/retarget.h), put on its floor.
Result<anim::Motion> LoadClip(const std::filesystem::path& file,
                              const control::CharacterSetup& setup, const std::string& where) {
  auto bvh = io::ReadBvh(file);
  if (!bvh) return bvh.error();
  const anim::Motion& capture = bvh->motion;
  const int leading = anim::LeadingPoseFrames(capture);
  anim::Motion clip =
      leading > 0 ? anim::ExtractRange(capture, leading / capture.frame_rate, capture.duration())
                  : capture;
  const anim::Skeleton& skeleton = setup.motion.skeleton;
  // the same rig of the same performer (bones within a millimetre) plays as it is; anything
  // else is retargeted, so its feet land where the character's legs reach
  bool same = clip.skeleton.names == skeleton.names && clip.skeleton.parents == skeleton.parents;
  for (int j = 0; same && j < skeleton.num_joints(); ++j) {
    same = (clip.skeleton.rest_offsets[j] - skeleton.rest_offsets[j]).norm() < 1e-3;
  }
  if (!same) {
    auto source_body = anim::BuildBodyModel(clip);
    if (!source_body) {
      Error e = source_body.error();
      e.where = fmt::format("{} ({})", where, file.string());
      return e;
    }
    clip = anim::RetargetMotion(clip, *source_body, skeleton, setup.body, setup.motion.frame(0));
  }
  return control::PlaceMotion(clip, setup.body, 0, Vec3::Zero());
}

Result<SupervisorSetup> BuildSupervisor(const io::SceneCharacter& c,
                                        const control::CharacterSetup& setup, int character) {
  const io::SceneSupervisor& s = *c.supervisor;
  SupervisorSetup out;
  out.spec =
      supervisor::SupervisorSpec{.character = character,
                                 .rate = s.rate,
                                 .blend_time = s.blend_time,
                                 .blend = s.blend == "linear" ? supervisor::BlendCurve::kLinear
                                                              : supervisor::BlendCurve::kSpline,
                                 .kk_blend_time = s.kk_blend_time,
                                 .start = s.start,
                                 .passive = s.passive};
  std::vector<io::SceneControllerDef> defs = c.controllers;
  if (defs.empty()) {
    defs.push_back(io::SceneControllerDef{.name = "motion", .loop = c.loop, .where = s.where});
  }
  for (const io::SceneControllerDef& d : defs) {
    controllers::ControllerConfig config{.name = d.name,
                                         .type = d.type,
                                         .where = d.where,
                                         .loop = d.loop,
                                         .threshold = d.threshold,
                                         .contact_threshold = d.contact_threshold,
                                         .passive = d.passive,
                                         .kd = setup.kd,
                                         .settle_time = d.settle_time,
                                         .settle_error = d.settle_error,
                                         .reach = d.reach,
                                         .horizon = d.horizon,
                                         .margin = d.margin};
    config.weights.velocity_weight = d.velocity_weight;
    for (const auto& [segment, weight] : d.weights) {
      config.weights.segment[static_cast<int>(*anim::SegmentFromName(segment))] = weight;
    }
    if (d.type != "clip") {
      // no clips to load
    } else if (d.clips.empty()) {
      config.clips.push_back(setup.motion);
    } else {
      for (const std::filesystem::path& file : d.clips) {
        auto clip = LoadClip(file, setup, d.where);
        if (!clip) return clip.error();
        config.clips.push_back(std::move(*clip));
      }
    }
    out.controllers.push_back(std::move(config));
  }
  return out;
}

}  // namespace

Result<std::vector<supervisor::Supervisor*>> AddSupervisors(
    std::vector<std::optional<SupervisorSetup>>& setups, control::Simulation& sim) {
  std::vector<supervisor::Supervisor*> out(sim.num_characters(), nullptr);
  const controllers::ControllerRegistry registry = controllers::DefaultControllerRegistry();
  for (int c = 0; c < sim.num_characters() && c < static_cast<int>(setups.size()); ++c) {
    if (!setups[c]) continue;
    std::vector<controllers::PoolEntry> pool;
    for (controllers::ControllerConfig& config : setups[c]->controllers) {
      // the tracking controllers follow with the character's own KD, as the simulation set it up
      // (its unsupported time derived from the motion)
      config.kd = *sim.kd_params(c);
      auto entries = registry.Create(config, sim.spec().characters[c].body);
      if (!entries) return entries.error();
      const int offset = static_cast<int>(pool.size());
      for (controllers::PoolEntry& e : *entries) {
        if (e.follow_through >= 0) e.follow_through += offset;
        pool.push_back(std::move(e));
      }
    }
    auto sup = supervisor::Supervisor::Create(setups[c]->spec, std::move(pool), sim);
    if (!sup) return sup.error();
    out[c] = static_cast<supervisor::Supervisor*>(&sim.AddHook(std::move(*sup)));
  }
  return out;
}

Result<SceneSimulation> BuildSimulationSpec(const io::Scene& scene) {
  // characters: capture, body model, placement in the world
  SceneSimulation out;
  control::SimulationSpec& spec = out.spec;
  spec = control::SimulationSpec{.timestep = scene.timestep,
                                 .gravity = scene.gravity,
                                 .ground_friction = scene.ground_friction};
  for (const io::SceneCharacter& c : scene.characters) {
    CharacterOptions ca{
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
    // a performer's frames land where the scene puts the capture: floor levelled onto z = 0,
    // then the turn and the offset (control::PlaceMotion)
    out.placements.push_back(setup.preparation.placement);
    // grips: the segment's body holds on at its joint (a hand at the wrist)
    for (std::size_t g = 0; g < c.grips.size(); ++g) {
      const io::SceneGrip& grip = c.grips[g];
      const int body = setup.body.segment_to_body[static_cast<int>(grip.segment)];
      if (body < 0) {
        return Error{"cannot set up the scene",
                     fmt::format("character[{}].grip[{}]", spec.characters.size(), g),
                     fmt::format("{} has no body for segment '{}'", c.name,
                                 anim::SegmentName(grip.segment))};
      }
      setup.grips.push_back(
          control::GripSetup{.body = body,
                             .target_w = grip.target,
                             .start = grip.start,
                             .end = grip.end.value_or(std::numeric_limits<double>::infinity())});
    }
    // an LS policy: the character's target becomes the composed and repaired motion
    out.ls_frames.emplace_back();
    out.ls_follow.emplace_back();
    out.ls_followed.emplace_back();
    out.ls_performers.emplace_back();
    out.ls_example_times.emplace_back();
    if (c.ls) {
      const std::string path = fmt::format("character[{}].ls", spec.characters.size());
      auto ls = BuildLs(*c.ls, setup, path);
      if (!ls) return ls.error();
      std::vector<double> example_times;  // empty: the example's own clock
      if (c.ls->recognizer) {
        // q_exp's time from the recognizer following the performer, frame by frame as a live
        // performer would be followed (recognition/example_clock.h)
        auto follow = LoadFollower(*c.ls, *ls, path);
        if (!follow) return follow.error();
        auto follower = recognition::PhaseFollower::Create(
            *follow, setup.motion.skeleton, setup.motion.frame(0), c.motion.string());
        if (!follower) return follower.error();
        example_times.resize(setup.motion.num_frames);
        out.ls_followed.back().resize(setup.motion.num_frames);
        for (int f = 0; f < setup.motion.num_frames; ++f) {
          example_times[f] = follower->Push(setup.motion.frame(f), f / setup.motion.frame_rate);
          out.ls_followed.back()[f] = follower->clock().following();
        }
        out.ls_follow.back() = std::move(*follow);
      }
      // the policy with the grips above: a hand's constraints hold only while it grips
      setup.ls = std::move(ls->spec);
      auto policy = control::CreateLsPolicy(setup);
      if (!policy) return policy.error();
      // the grips are on scene time, the motion's frames on motion time
      std::vector<double> scene_times(setup.motion.num_frames);
      for (int f = 0; f < setup.motion.num_frames; ++f) {
        scene_times[f] = FirstSceneTime(setup, f / setup.motion.frame_rate);
      }
      out.ls_performers.back() = setup.motion;
      // a dynamic character's frames are composed again, with what its body touches, as the
      // simulation reaches them (control::LsStream, in `tandem run` and `tandem serve`): up
      // front only the frames its start state is sampled from (the motion time at 0 and the two
      // after), the rest stay the performer's until then
      int upfront = setup.motion.num_frames;
      if (control::ComposedInLoop(setup)) {
        const double rate = setup.motion.frame_rate;
        upfront = std::clamp(static_cast<int>(std::floor(setup.start * rate)) + 3, 1, upfront);
      }
      anim::Motion head = setup.motion;
      if (upfront < head.num_frames) {
        const auto values = static_cast<std::size_t>(upfront) * head.num_joints();
        head.translations.resize(values);
        head.rotations.resize(values);
        head.num_frames = upfront;
      }
      const auto first = [&](const std::vector<double>& times) {
        return std::span<const double>(times).first(
            std::min(times.size(), static_cast<std::size_t>(upfront)));
      };
      head = control::ApplyLsPolicy(*policy, head, &out.ls_frames.back(), first(example_times),
                                    first(scene_times));
      std::copy(head.translations.begin(), head.translations.end(),
                setup.motion.translations.begin());
      std::copy(head.rotations.begin(), head.rotations.end(), setup.motion.rotations.begin());
      out.ls_example_times.back() = std::move(example_times);
    }
    out.supervisors.emplace_back();
    if (c.supervisor) {
      auto sup = BuildSupervisor(c, setup, static_cast<int>(spec.characters.size()));
      if (!sup) return sup.error();
      out.supervisors.back() = std::move(*sup);
    }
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

}  // namespace tandem::runtime
