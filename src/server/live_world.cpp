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

Result<LiveWorld> LiveWorld::Create(
    control::SimulationSpec spec, std::vector<Transform> placements,
    std::vector<std::optional<recognition::PhaseFollowerSpec>> follow,
    std::vector<std::optional<ScenePerformer>> scene_performers,
    std::vector<std::optional<runtime::SupervisorSetup>> supervisors) {
  if (!placements.empty() && placements.size() != spec.characters.size()) {
    return Error{"cannot start the live world", "placements", "one per character is needed"};
  }
  if (!follow.empty() && follow.size() != spec.characters.size()) {
    return Error{"cannot start the live world", "follow", "one per character is needed"};
  }
  if (!scene_performers.empty() && scene_performers.size() != spec.characters.size()) {
    return Error{"cannot start the live world", "scene_performers", "one per character is needed"};
  }
  if (!supervisors.empty() && supervisors.size() != spec.characters.size()) {
    return Error{"cannot start the live world", "supervisors", "one per character is needed"};
  }
  follow.resize(spec.characters.size());
  scene_performers.resize(spec.characters.size());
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
  live.placements_ = std::move(placements);
  live.supervisors_ = std::move(supervisors);
  live.live_.resize(spec.characters.size());
  live.ls_.resize(spec.characters.size());
  for (std::size_t c = 0; c < spec.characters.size(); ++c) {
    if (!spec.characters[c].ls) continue;
    // with the character's grips: a hand's constraints hold only while it grips
    auto policy = control::CreateLsPolicy(spec.characters[c]);
    if (!policy) {
      return Error{"cannot start the live world",
                   fmt::format("character '{}': {}", spec.characters[c].name, policy.error().where),
                   policy.error().why};
    }
    live.ls_[c].emplace(std::move(*policy));
  }
  live.follow_.resize(spec.characters.size());
  for (std::size_t c = 0; c < spec.characters.size(); ++c) {
    if (!follow[c]) continue;
    const control::CharacterSetup& setup = spec.characters[c];
    if (!setup.ls) {
      return Error{"cannot start the live world", fmt::format("character '{}'", setup.name),
                   "a recognizer drives q_exp, so the character needs an LS policy"};
    }
    auto follower =
        recognition::PhaseFollower::Create(*follow[c], setup.ls->skeleton, setup.ls->reference,
                                           fmt::format("character '{}'", setup.name));
    if (!follower) {
      return Error{"cannot start the live world", follower.error().where, follower.error().why};
    }
    live.follow_[c].emplace(std::move(*follower));
  }
  live.scene_performers_.resize(spec.characters.size());
  for (std::size_t c = 0; c < spec.characters.size(); ++c) {
    live.live_[c].frames.skeleton = spec.characters[c].motion.skeleton;
    // a kinematic character's touches change nothing: it plays the motion composed up front
    const control::CharacterSetup& setup = spec.characters[c];
    ScenePerformer* scene = scene_performers[c] ? &*scene_performers[c] : nullptr;
    if (!scene || !control::ComposedInLoop(setup)) continue;
    if (!scene->following.empty() && scene->following.size() != scene->example_times.size()) {
      return Error{"cannot start the live world", fmt::format("character '{}'", setup.name),
                   "the scene performer needs one 'following' flag per example time"};
    }
    live.scene_performers_[c] = std::move(*scene);
  }
  if (auto st = live.Build(std::move(spec)); !st) return st.error();
  return live;
}

// (re)builds the simulation; live targets are kept, and live characters start on them
Status LiveWorld::Build(control::SimulationSpec spec) {
  auto sim = control::Simulation::Create(std::move(spec));
  if (!sim) return Error{"cannot start the live world", sim.error().where, sim.error().why};
  sim_.emplace(std::move(*sim));
  auto added = runtime::AddSupervisors(supervisors_, *sim_);
  if (!added) return Error{"cannot start the live world", added.error().where, added.error().why};
  supervised_ = std::move(*added);
  pushes_.clear();
  // the scene performers composed from their first frame again, on this simulation
  streams_.assign(num_characters(), std::nullopt);
  for (int c = 0; c < num_characters(); ++c) {
    if (!scene_performers_[c]) continue;
    auto stream = control::LsStream::Create(*sim_, c, scene_performers_[c]->motion,
                                            scene_performers_[c]->example_times);
    if (!stream)
      return Error{"cannot start the live world", stream.error().where, stream.error().why};
    streams_[c].emplace(std::move(*stream));
    streams_[c]->ComposeAhead(*sim_, time());
  }
  for (int c = 0; c < num_characters(); ++c) {
    if (live_[c].frames.num_frames == 0) continue;
    UpdateTarget(c);
    sim_->world().SetCharacterState(c, *live_target_);
  }
  return {};
}

const control::LsFrame* LiveWorld::ls_frame(int c) const {
  if (!ls_[c]) return nullptr;
  if (live_[c].frames.num_frames > 0) return &ls_[c]->last();
  const int f = scene_frame(c);
  return f >= 0 ? &streams_[c]->frames()[f] : nullptr;
}

int LiveWorld::scene_frame(int c) const {
  if (!streams_[c] || live_[c].frames.num_frames > 0 || streams_[c]->frames().empty()) return -1;
  const double rate = spec().characters[c].motion.frame_rate;
  const int f = static_cast<int>(std::floor(sim_->MotionTime(c, time()) * rate + 1e-9));
  return std::clamp(f, 0, static_cast<int>(streams_[c]->frames().size()) - 1);
}

int LiveWorld::FindCharacter(const std::string& name) const {
  for (int c = 0; c < num_characters(); ++c) {
    if (spec().characters[c].name == name) return c;
  }
  return -1;
}

int LiveWorld::num_joints(int character) const {
  return spec().characters[character].motion.num_joints();
}

void LiveWorld::UpdateTarget(int c) {
  const Live& l = live_[c];
  if (l.frames.num_frames == 0) {
    sim_->ClearExternalTarget(c);
    return;
  }
  // the newest live frame, moving as the last frames moved
  live_target_ =
      physics::SampleKinematicState(spec().characters[c].body, l.frames, l.frames.duration());
  sim_->SetExternalTarget(c, *live_target_);
}

void LiveWorld::SetLivePose(int c, const PoseFrame& frame, double rate) {
  const control::CharacterSetup& setup = spec().characters[c];
  Live& l = live_[c];
  const bool started = !l.active;
  if (started) {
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
  l.time = started ? 0.0 : l.time + 1.0 / rate;
  if (ls_[c]) {
    // a new performer starts the policy afresh (contact states, x); the example runs on the
    // simulation's clock, or where the recognizer following the performer says it is; the
    // grips are on the simulation's clock either way
    if (started) ls_[c]->Reset();
    const double dt = started ? 0.0 : 1.0 / rate;
    // what the simulated character touches now is constrained for it, as in `tandem run`
    // (control/ls_stream.h): landed feet make x 0 on legs the performer stands on
    control::TouchingEffectors(*sim_, c, ls_[c]->spec().effectors, touching_);
    if (follow_[c]) {
      if (started) follow_[c]->Reset();
      pose =
          ls_[c]->ApplyAtExampleTime(pose, follow_[c]->Push(pose, l.time), time(), dt, touching_);
    } else {
      pose = ls_[c]->Apply(pose, time(), dt, touching_);
    }
  }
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
      {"performer", time(), spec().characters[c].name, "performer left; holding the last pose"});
}

int LiveWorld::FindBody(int c, const std::string& name, Error& error) const {
  const auto seg = anim::SegmentFromName(name);
  const int b = seg ? spec().characters[c].body.segment_to_body[static_cast<int>(*seg)] : -1;
  if (b < 0) {
    error = Error{"bad control command", "body",
                  fmt::format("\"{}\" is not a body of {} (use segment names: pelvis, thorax, "
                              "head, hand_l, ...)",
                              name, spec().characters[c].name)};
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
    sim_->Throw(object, *c, b, t->from, t->speed);
    events_.push_back({"throw", time(), spec().objects[object].name,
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
    // a kinematic supervised character feels it: physics takes it from the next step on
    if (supervised_[*c]) supervised_[*c]->Disturb(fmt::format("{} pushed", p->body));
    events_.push_back({"push", time(), p->character,
                       fmt::format("{} pushed with {:.0f} N for {:.2f} s", p->body, p->force.norm(),
                                   p->duration)});
    return {};
  }
  if (const auto* s = std::get_if<SetCommand>(&command)) {
    auto c = character(s->character);
    if (!c) return c.error();
    const control::KdParams* current = sim_->kd_params(*c);
    if (!current) {
      return Error{"bad control command", "character",
                   fmt::format("\"{}\" is not under the KD controller", s->character)};
    }
    control::KdParams kd = *current;
    if (s->alpha) kd.support.alpha = *s->alpha;
    if (s->y) kd.fixed_y = *s->y;
    if (s->kp) kd.k_p = *s->kp;
    if (s->dp) kd.d_p = *s->dp;
    if (s->kq) kd.tracker.k_q = *s->kq;
    if (s->dq) kd.tracker.d_q = *s->dq;
    sim_->SetKdParams(*c, kd);
    events_.push_back({"set", time(), s->character,
                       fmt::format("alpha {:.2f}, y {}", kd.support.alpha,
                                   kd.fixed_y ? fmt::format("{:.2f}", *kd.fixed_y) : "rule")});
    return {};
  }
  if (std::holds_alternative<ResetCommand>(command)) {
    // the scene again, with the gains set since: a copy, since the old simulation owns it
    if (auto st = Build(sim_->spec()); !st) return st;
    events_.push_back({"reset", 0.0, "", "world rebuilt from the scene"});
    return {};
  }
  return {};  // pause and step belong to the loop
}

void LiveWorld::Step() {
  // pushes in progress: loads before the controllers' own, all summed by the world
  std::erase_if(pushes_, [&](const Push& p) { return p.until <= time(); });
  for (const Push& p : pushes_) sim_->world().ApplyBodyForce(p.character, p.body, p.force);
  // an undriven LS character's frames, composed with what its body touches as it reaches them
  for (int c = 0; c < num_characters(); ++c) {
    if (streams_[c] && live_[c].frames.num_frames == 0) {
      streams_[c]->ComposeAhead(*sim_, time() + spec().timestep);
    }
  }
  sim_->Step();
  for (const control::SimulationEvent& e : sim_->TakeEvents()) {
    events_.push_back(ToLiveEvent(e));
  }
  if (events_.size() > kMaxEvents) {
    events_.erase(events_.begin(), events_.end() - static_cast<std::ptrdiff_t>(kMaxEvents));
  }
}

std::string LiveWorld::SceneJson() const { return server::SceneJson(spec()); }

std::string LiveWorld::StateJson(double realtime_factor, bool paused, std::uint64_t publish_seq) {
  std::vector<CharacterFrame> frames;
  frames.reserve(num_characters());
  // an LS character's view: x at each body's joint, where q_exp is, the recognizer's state
  std::vector<std::vector<double>> body_x(num_characters());
  std::vector<LsView> views(num_characters());
  for (int c = 0; c < num_characters(); ++c) {
    const control::CharacterSetup& setup = spec().characters[c];
    const control::CharacterMetrics& m = sim_->metrics(c);
    const control::LsFrame* ls = ls_frame(c);
    if (ls) {
      for (const anim::Body& b : setup.body.bodies) body_x[c].push_back(ls->x[b.joint]);
      // before a live frame, the scene performer's frame, followed as `tandem run` records it
      const int scene = scene_frame(c);
      const std::vector<std::uint8_t>* scene_following =
          scene >= 0 ? &scene_performers_[c]->following : nullptr;
      int following = follow_[c] ? int{follow_[c]->clock().following()} : -1;
      if (scene_following) {
        following = scene_following->empty() ? -1 : int{(*scene_following)[scene] != 0};
      }
      views[c] = LsView{.x = body_x[c],
                        .example_time = ls->example_time,
                        .action = follow_[c] ? std::string_view(follow_[c]->action()) : "",
                        .following = following};
    }
    frames.push_back(CharacterFrame{.name = setup.name,
                                    .body = &setup.body,
                                    .bodies_w = sim_->state(c).bodies.bodies_w,
                                    .target_w = sim_->target(c).bodies_w,
                                    .y = m.y,
                                    .error = m.tracking_error_mean,
                                    .live = live_[c].active,
                                    .performer_seq = live_[c].seq,
                                    .ls = ls ? &views[c] : nullptr,
                                    .controller = sim_->controller_name(c),
                                    .dynamic = sim_->dynamic(c)});
  }
  std::vector<Transform> objects;
  for (std::size_t o = 0; o < spec().objects.size(); ++o) {
    objects.push_back(sim_->world().ObjectPose(static_cast<int>(o)));
  }
  std::string out =
      server::StateJson(time(), realtime_factor, paused, publish_seq, frames, objects, events_);
  events_.clear();
  return out;
}

}  // namespace tandem::server
