#include "tandem/server/live_world.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>

#include "tandem/anim/body_model.h"

namespace tandem::server {
namespace {

constexpr double kProjectileRadius = 0.1;  // [m]
constexpr double kProjectileMass = 1.0;    // [kg]
constexpr int kLiveFrames = 3;             // frames kept for the live target's velocities
constexpr std::size_t kMaxEvents = 256;    // between two publishes; older ones are dropped

}  // namespace

Result<LiveWorld> LiveWorld::Create(control::SimulationSpec spec,
                                    std::vector<Transform> placements) {
  if (!placements.empty() && placements.size() != spec.characters.size()) {
    return Error{"cannot start the live world", "placements", "one per character is needed"};
  }
  placements.resize(spec.characters.size(), Transform::Identity());
  // the projectile pool for throw commands, parked far from everything
  LiveWorld live;
  live.first_projectile_ = static_cast<int>(spec.objects.size());
  for (int i = 0; i < kProjectiles; ++i) {
    physics::ObjectSpec o{
        .name = fmt::format("projectile_{}", i),
        .shape = physics::Shape::kSphere,
        .size = Vec3(kProjectileRadius, 0, 0),
        .mass = kProjectileMass,
        .dynamic = true,
        .pose = Transform{Quat::Identity(), Vec3(100 + 2 * i, 100, kProjectileRadius)}};
    spec.objects.push_back(o);
  }
  live.spec_ = std::move(spec);
  live.placements_ = std::move(placements);
  const int n = live.num_characters();
  live.live_.resize(n);
  for (int c = 0; c < n; ++c) {
    live.kd_.push_back(live.spec_.characters[c].kd);
    live.kd_.back().timestep = live.spec_.timestep;
    live.live_[c].frames.skeleton = live.spec_.characters[c].motion.skeleton;
  }
  if (auto st = live.Build(); !st) return st.error();
  return live;
}

// (re)builds the world and controllers from the spec; live targets are kept
Status LiveWorld::Build() {
  physics::WorldSpec ws{.timestep = spec_.timestep,
                        .gravity = spec_.gravity,
                        .ground_friction = spec_.ground_friction};
  for (const control::CharacterSetup& c : spec_.characters) {
    if (c.motion.num_frames < 1) {
      return Error{"cannot start the live world", c.name, "the character's motion is empty"};
    }
    ws.characters.push_back(
        physics::CharacterSpec{.name = c.name, .body = c.body, .joint_damping = c.joint_damping});
  }
  ws.objects = spec_.objects;
  world_.reset();
  auto world = physics::World::Create(ws);
  if (!world) return world.error();
  world_.emplace(std::move(*world));
  const int n = num_characters();
  controllers_.clear();
  controllers_.resize(n);
  targets_.assign(n, {});
  errors_.assign(n, 0.0);
  pushes_.clear();
  aimed_done_.assign(spec_.aimed_launches.size(), false);
  for (int c = 0; c < n; ++c) {
    const control::CharacterSetup& setup = spec_.characters[c];
    if (setup.controller == control::ControllerKind::kKd)
      controllers_[c].emplace(setup.body, kd_[c]);
    UpdateTarget(c);
    world_->SetKinematicTarget(c, targets_[c]);
    world_->SetCharacterState(c, targets_[c]);
    world_->SetKinematic(c, setup.controller == control::ControllerKind::kKinematic);
  }
  return {};
}

int LiveWorld::FindCharacter(const std::string& name) const {
  for (int c = 0; c < num_characters(); ++c) {
    if (spec_.characters[c].name == name) return c;
  }
  return -1;
}

int LiveWorld::num_joints(int character) const {
  return spec_.characters[character].motion.num_joints();
}

void LiveWorld::UpdateTarget(int c) {
  const control::CharacterSetup& setup = spec_.characters[c];
  const Live& l = live_[c];
  if (l.frames.num_frames > 0) {
    // the newest live frame, moving as the last frames moved
    targets_[c] = physics::SampleKinematicState(setup.body, l.frames, l.frames.duration());
    return;
  }
  const double duration = setup.motion.duration();
  double m = setup.start + (world_ ? world_->time() + spec_.timestep : 0.0);
  if (setup.loop && duration > 0) m = std::fmod(m, duration);
  targets_[c] =
      physics::SampleKinematicState(setup.body, setup.motion, std::clamp(m, 0.0, duration));
}

void LiveWorld::SetLivePose(int c, const PoseFrame& frame, double rate) {
  const control::CharacterSetup& setup = spec_.characters[c];
  Live& l = live_[c];
  if (!l.active) {
    events_.push_back({"performer", time(), setup.name, "live pose stream started"});
  }
  l.active = true;
  l.seq = frame.seq;
  if (l.frames.frame_rate != rate) {
    // a new rate: old frames would give wrong velocities
    l.frames.frame_rate = rate;
    l.frames.num_frames = 0;
    l.frames.translations.clear();
    l.frames.rotations.clear();
  }
  // the pose on the character's skeleton: streamed rotations, the scene motion's bone offsets,
  // the root placed in the world
  const int nj = setup.motion.num_joints();
  anim::Pose pose;
  pose.translations.assign(setup.motion.translations.begin(),
                           setup.motion.translations.begin() + nj);
  pose.rotations = frame.rotations;
  const Transform& place = placements_[c];
  pose.translations[0] = place.Apply(frame.root);
  pose.rotations[0] = (place.rotation * frame.rotations[0]).normalized();
  if (l.frames.num_frames >= kLiveFrames) {
    l.frames.translations.erase(l.frames.translations.begin(), l.frames.translations.begin() + nj);
    l.frames.rotations.erase(l.frames.rotations.begin(), l.frames.rotations.begin() + nj);
    --l.frames.num_frames;
  }
  l.frames.AppendFrame(pose);
  UpdateTarget(c);
}

void LiveWorld::ReleaseLive(int c) {
  Live& l = live_[c];
  if (!l.active) return;
  l.active = false;
  // hold the last pose, still
  if (l.frames.num_frames > 1) {
    const int nj = l.frames.num_joints();
    const auto keep = static_cast<std::ptrdiff_t>(l.frames.num_frames - 1) * nj;
    l.frames.translations.erase(l.frames.translations.begin(),
                                l.frames.translations.begin() + keep);
    l.frames.rotations.erase(l.frames.rotations.begin(), l.frames.rotations.begin() + keep);
    l.frames.num_frames = 1;
  }
  UpdateTarget(c);
  events_.push_back(
      {"performer", time(), spec_.characters[c].name, "performer left; holding the last pose"});
}

int LiveWorld::FindBody(int c, const std::string& name, Error& error) const {
  const auto seg = anim::SegmentFromName(name);
  const int b = seg ? spec_.characters[c].body.segment_to_body[static_cast<int>(*seg)] : -1;
  if (b < 0) {
    error = Error{"bad control command", "body",
                  fmt::format("\"{}\" is not a body of {} (use segment names: pelvis, thorax, "
                              "head, hand_l, ...)",
                              name, spec_.characters[c].name)};
  }
  return b;
}

Status LiveWorld::Apply(const Command& command) {
  auto character = [&](const std::string& name) -> Result<int> {
    const int c = FindCharacter(name);
    if (c < 0) {
      return Error{"bad control command", "character", fmt::format("no character \"{}\"", name)};
    }
    return c;
  };
  if (const auto* t = std::get_if<ThrowCommand>(&command)) {
    auto c = character(t->character);
    if (!c) return c.error();
    Error e;
    const int b = FindBody(*c, t->body, e);
    if (b < 0) return e;
    const int object = first_projectile_ + next_projectile_;
    next_projectile_ = (next_projectile_ + 1) % kProjectiles;
    Throw(*c, b, t->from, t->speed, object);
    events_.push_back({"throw", time(), spec_.objects[object].name,
                       fmt::format("at {}:{} at {:.1f} m/s", t->character, t->body, t->speed)});
    return {};
  }
  if (const auto* p = std::get_if<PushCommand>(&command)) {
    auto c = character(p->character);
    if (!c) return c.error();
    Error e;
    const int b = FindBody(*c, p->body, e);
    if (b < 0) return e;
    pushes_.push_back({*c, b, p->force, time() + p->duration});
    events_.push_back({"push", time(), p->character,
                       fmt::format("{} pushed with {:.0f} N for {:.2f} s", p->body, p->force.norm(),
                                   p->duration)});
    return {};
  }
  if (const auto* s = std::get_if<SetCommand>(&command)) {
    auto c = character(s->character);
    if (!c) return c.error();
    control::KdParams& kd = kd_[*c];
    if (s->alpha) kd.support.alpha = *s->alpha;
    if (s->y) kd.fixed_y = *s->y;
    if (s->kp) kd.k_p = *s->kp;
    if (s->dp) kd.d_p = *s->dp;
    if (s->kq) kd.tracker.k_q = *s->kq;
    if (s->dq) kd.tracker.d_q = *s->dq;
    if (controllers_[*c]) controllers_[*c].emplace(spec_.characters[*c].body, kd);
    events_.push_back({"set", time(), s->character,
                       fmt::format("alpha {:.2f}, y {}", kd.support.alpha,
                                   kd.fixed_y ? fmt::format("{:.2f}", *kd.fixed_y) : "rule")});
    return {};
  }
  if (std::holds_alternative<ResetCommand>(command)) {
    if (auto st = Build(); !st) return st;
    events_.push_back({"reset", 0.0, "", "world rebuilt from the scene"});
    return {};
  }
  return {};  // pause and step belong to the loop
}

void LiveWorld::Throw(int c, int b, const Vec3& from, double speed, int object) {
  // from beside the body in the character's frame, ballistic, leading the body's motion
  const physics::CharacterState s = world_->GetCharacterState(c);
  const anim::BodyModel& body = spec_.characters[c].body;
  const auto at = [&](anim::Segment seg) {
    return s.bodies.bodies_w[body.segment_to_body[static_cast<int>(seg)]].translation;
  };
  Vec3 left = at(anim::Segment::kThighLeft) - at(anim::Segment::kThighRight);
  left.z() = 0;
  left = left.norm() > 1e-6 ? Vec3(left.normalized()) : Vec3::UnitY();
  const Vec3 forward = left.cross(Vec3::UnitZ());
  const Vec3 aim = s.com_positions_w[b];
  const Vec3 start = aim + from.x() * forward + from.y() * left + from.z() * Vec3::UnitZ();
  double flight = std::max((start - aim).norm(), 0.05) / speed;
  Vec3 velocity = Vec3::Zero();
  for (int k = 0; k < 8; ++k) {
    const Vec3 hit = aim + s.bodies.linear_velocities_w[b] * flight;
    velocity = (hit - start) / flight - 0.5 * spec_.gravity * flight;
    flight *= velocity.norm() / speed;
  }
  world_->LaunchObject(object, start, velocity);
}

void LiveWorld::Step() {
  // the scene's aimed launches, when due
  for (std::size_t i = 0; i < spec_.aimed_launches.size(); ++i) {
    const control::AimedLaunch& a = spec_.aimed_launches[i];
    if (aimed_done_[i] || a.time > time() + 0.5 * spec_.timestep) continue;
    aimed_done_[i] = true;
    const int b = spec_.characters[a.character].body.segment_to_body[static_cast<int>(a.segment)];
    if (b >= 0) Throw(a.character, b, a.from, a.speed, a.object);
  }
  const std::span<const physics::Contact> contacts = world_->Contacts();  // valid until Step
  for (int c = 0; c < num_characters(); ++c) {
    if (live_[c].frames.num_frames == 0) UpdateTarget(c);
    world_->SetKinematicTarget(c, targets_[c]);
    if (controllers_[c] && !world_->kinematic(c)) {
      controllers_[c]->Apply(*world_, c, targets_[c], contacts);
    }
  }
  // pushes in progress
  std::erase_if(pushes_, [&](const Push& p) { return p.until <= time(); });
  for (const Push& p : pushes_) world_->ApplyBodyForce(p.character, p.body, p.force);
  world_->Step();
  for (const physics::WorldEvent& e : world_->TakeEvents()) {
    const bool launch = e.kind == physics::WorldEvent::Kind::kLaunch;
    events_.push_back({launch ? "launch" : "divergence", e.time,
                       launch ? spec_.objects[e.index].name : spec_.characters[e.index].name,
                       e.detail});
  }
  if (events_.size() > kMaxEvents) {
    events_.erase(events_.begin(), events_.end() - static_cast<std::ptrdiff_t>(kMaxEvents));
  }
}

std::string LiveWorld::SceneJson() const { return server::SceneJson(spec_); }

std::string LiveWorld::StateJson(double realtime_factor, bool paused, std::uint64_t publish_seq) {
  std::vector<physics::CharacterState> states;
  std::vector<CharacterFrame> frames;
  states.reserve(num_characters());
  for (int c = 0; c < num_characters(); ++c) {
    const control::CharacterSetup& setup = spec_.characters[c];
    states.push_back(world_->GetCharacterState(c));
    errors_[c] = MeanTrackingError(setup.body, states[c].com_positions_w, targets_[c].bodies_w);
    CharacterFrame f{
        .name = setup.name,
        .body = &setup.body,
        .bodies_w = states[c].bodies.bodies_w,
        .target_w = targets_[c].bodies_w,
        .default_y = setup.controller == control::ControllerKind::kKinematic ? 1.0 : 0.0,
        .error = errors_[c],
        .live = live_[c].active,
        .performer_seq = live_[c].seq};
    if (controllers_[c]) f.y = controllers_[c]->y();
    frames.push_back(f);
  }
  std::vector<Transform> objects;
  for (std::size_t o = 0; o < spec_.objects.size(); ++o) {
    objects.push_back(world_->ObjectPose(static_cast<int>(o)));
  }
  std::string out =
      server::StateJson(time(), realtime_factor, paused, publish_seq, frames, objects, events_);
  events_.clear();
  return out;
}

}  // namespace tandem::server
