#include "tandem/supervisor/supervisor.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "tandem/anim/body_model.h"
#include "tandem/controllers/pose_features.h"
#include "tandem/core/assert.h"

namespace tandem::supervisor {
namespace {

// [s] a D→D switch straight back to the controller just left within this long is a cycle
constexpr double kCycleWindow = 1.0;

}  // namespace

using controllers::ControllerStatus;
using controllers::ControlMode;

const char* TransitionName(Transition t) {
  switch (t) {
    case Transition::kKinematicToDynamic:
      return "K->D";
    case Transition::kDynamicToKinematic:
      return "D->K";
    case Transition::kKinematicToKinematic:
      return "K->K";
    case Transition::kDynamicToDynamic:
      break;
  }
  return "D->D";
}

namespace {

Transition TransitionBetween(ControlMode from, ControlMode to) {
  const bool from_k = from == ControlMode::kKinematic, to_k = to == ControlMode::kKinematic;
  return from_k ? (to_k ? Transition::kKinematicToKinematic : Transition::kKinematicToDynamic)
                : (to_k ? Transition::kDynamicToKinematic : Transition::kDynamicToDynamic);
}

}  // namespace

Supervisor::Supervisor(SupervisorSpec spec, std::vector<PoolEntry> pool)
    : spec_(std::move(spec)), pool_(std::move(pool)) {}

Result<std::unique_ptr<Supervisor>> Supervisor::Create(SupervisorSpec spec,
                                                       std::vector<PoolEntry> pool,
                                                       control::Simulation& sim) {
  const auto fail = [&](std::string why) {
    return Error{"cannot set up the supervisor",
                 spec.character >= 0 && spec.character < sim.num_characters()
                     ? sim.spec().characters[spec.character].name
                     : "supervisor",
                 std::move(why)};
  };
  if (spec.character < 0 || spec.character >= sim.num_characters()) {
    return fail("no such character");
  }
  if (!sim.kd_params(spec.character)) {
    return fail("a supervised character needs controller = \"kd\" (its dynamic controllers' KD)");
  }
  if (pool.empty()) return fail("the controller pool is empty");
  if (!(spec.rate > 0 && std::isfinite(spec.rate))) return fail("the rate must be > 0 Hz");
  if (!(spec.blend_time > 0) || !(spec.kk_blend_time > 0)) {
    return fail("blend times must be > 0 s");
  }
  int start = -1;
  for (std::size_t i = 0; i < pool.size(); ++i) {
    if (!pool[i].controller) return fail("a controller of the pool is missing");
    const int f = pool[i].follow_through;
    if (f >= 0 && (f >= static_cast<int>(pool.size()) || !pool[f].controller ||
                   pool[f].controller->mode() != ControlMode::kDynamic)) {
      return fail(fmt::format("{}'s follow-through is not a dynamic controller of the pool",
                              pool[i].controller->name()));
    }
    if (start < 0 && (spec.start.empty() ? pool[i].controller->mode() == ControlMode::kKinematic
                                         : pool[i].controller->name() == spec.start)) {
      start = static_cast<int>(i);
    }
  }
  if (start < 0 || pool[start].controller->mode() != ControlMode::kKinematic) {
    return fail(spec.start.empty()
                    ? "the pool has no kinematic controller to start with"
                    : fmt::format("the start controller \"{}\" is not a kinematic controller of "
                                  "the pool",
                                  spec.start));
  }
  std::unique_ptr<Supervisor> s(new Supervisor(std::move(spec), std::move(pool)));
  s->active_ = start;
  s->broken_.assign(s->pool_.size(), false);
  s->standing_height_ = anim::StandingPelvisHeight(sim.spec().characters[s->spec_.character].body);
  // the start controller takes the character where the simulation put it, at its first frame
  // that matches (the character starts on its own motion, which is usually the start's clip)
  const int c = s->spec_.character;
  for (const PoolEntry& e : s->pool_) {
    s->follows_motion_ |= e.controller->follows_motion();
    s->interrupts_ |= e.controller->interrupts();
  }
  s->UpdateView(sim, sim.time());
  if (s->follows_motion_) s->view_.motion_target = &sim.BaseTarget(c);
  s->UpdateFeatures();
  controllers::Controller& first = *s->pool_[start].controller;
  const std::optional<controllers::Bid> bid = first.CanActivate(s->view_);
  first.Activate(s->view_, bid.value_or(controllers::Bid{}));
  sim.SetControllerName(c, first.name());
  sim.SetDynamic(c, false);
  return s;
}

void Supervisor::UpdateView(const control::Simulation& sim, double time) {
  const int c = spec_.character;
  const anim::BodyModel& body = sim.spec().characters[c].body;
  const physics::CharacterState& state = sim.state(c);
  sim.world().GetStruckJointState(c, joints_);
  const control::CharacterMetrics& m = sim.metrics(c);
  view_ = controllers::CharacterView{
      .time = time,
      .body = &body,
      .state = &state,
      .standing_height = standing_height_,
      .fallen = m.fallen,
      .tracking_error = m.tracking_error_mean,
      .balance = controllers::AssessBalance(body, state, standing_height_),
      .dynamic = sim.dynamic(c),
      .touched = time - last_touch_ < 0.1,
  };
}

void Supervisor::UpdateFeatures() {
  features_.resize(controllers::FeatureSize(*view_.body));
  controllers::PoseFeatures(*view_.body, view_.state->bodies, joints_, features_);
  view_.features = features_;
}

void Supervisor::Request(int to, std::string reason) {
  TANDEM_ASSERT(to >= 0 && to < pool_size(), "a controller of the pool");
  pending_ = to;
  pending_reason_ = std::move(reason);
  pending_request_ = true;
}

void Supervisor::Disturb(std::string reason) {
  last_touch_ = view_.time;
  const int follow = pool_[active_].follow_through;
  if (pool_[active_].controller->mode() != ControlMode::kKinematic || pending_ >= 0 || follow < 0) {
    return;
  }
  pending_ = follow;
  pending_reason_ = std::move(reason);
}

void Supervisor::BeforeStep(control::Simulation& sim) {
  const int c = spec_.character;
  const double dt = sim.spec().timestep;
  const double t_next = sim.time() + dt;
  UpdateView(sim, t_next);
  if (follows_motion_) view_.motion_target = &sim.BaseTarget(c);
  if (interrupts_) {
    // the world's moving objects, for the controllers that watch them
    objects_.clear();
    const std::vector<physics::ObjectSpec>& objects = sim.spec().objects;
    for (int o = 0; o < static_cast<int>(objects.size()); ++o) {
      if (!objects[o].dynamic) continue;
      const Vec3& size = objects[o].size;
      objects_.push_back({.index = o,
                          .position = sim.world().ObjectPose(o).translation,
                          .velocity = sim.world().ObjectVelocity(o),
                          .radius = objects[o].shape == physics::Shape::kSphere ? size.x()
                                    : objects[o].shape == physics::Shape::kCapsule
                                        ? size.x() + size.y()
                                        : size.norm()});
    }
    view_.objects = objects_;
  }
  const bool arbitrating = t_next >= next_arbitration_ - 0.5 * dt;
  // The physics puts a character whose simulation blew up back on its target, kinematic, and
  // reports it (World::Step); what follows is the supervisor's decision: the dynamic controller
  // it was under has failed, the best bid takes over (a clip matching the target it was put on),
  // else physics goes on from that sane state.
  const bool diverged =
      pool_[active_].controller->mode() == ControlMode::kDynamic && !sim.dynamic(c);
  if (pending_ >= 0 || arbitrating || diverged) UpdateFeatures();  // what bids are made on
  if (diverged) {
    const std::string& name = pool_[active_].controller->name();
    sim.AddEvent({control::EventKind::kControllerFailed,
                  sim.time(),
                  sim.spec().characters[c].name,
                  fmt::format("{}: the physics diverged under it (put back on its target)", name),
                  {{"controller", name}, {"why", "diverged"}}});
    pending_ = -1;
    if (!Arbitrate(sim, true)) sim.SetDynamic(c, true);
  } else if (pending_ >= 0) {
    const int to = std::exchange(pending_, -1);
    const Transition t =
        TransitionBetween(pool_[active_].controller->mode(), pool_[to].controller->mode());
    // a request into a kinematic clip enters where its bid says, if it bids
    std::optional<controllers::Bid> bid;
    if (std::exchange(pending_request_, false) &&
        pool_[to].controller->mode() == ControlMode::kKinematic) {
      bid = pool_[to].controller->CanActivate(view_);
    }
    Switch(sim, to, t, std::move(pending_reason_), bid ? &*bid : nullptr);
  } else if (arbitrating) {
    next_arbitration_ = t_next + 1.0 / spec_.rate;
    Arbitrate(sim, false);
  }
  if (!ActiveTarget()) {
    // a controller that throws or gives a target that is not finite is failed, not the run:
    // another takes over if one bids, else the character is left to physics where it is
    const std::string why = std::exchange(failure_, {});
    broken_[active_] = true;
    sim.AddEvent({control::EventKind::kControllerFailed,
                  sim.time(),
                  sim.spec().characters[c].name,
                  fmt::format("{}: {}", pool_[active_].controller->name(), why),
                  {{"controller", pool_[active_].controller->name()}, {"why", why}}});
    UpdateFeatures();
    if (!Arbitrate(sim, true) || !ActiveTarget()) {
      const physics::KinematicState& now = sim.state(c).bodies;
      target_ = now;
      physics::StopKinematicState(target_);
      blend_.Stop();
      sim.SetDynamic(c, true);
      sim.SetFallsByTarget(c, false);
      sim.SetControllerName(c, "none (failed)");
      sim.SetControllerTarget(c, target_);
      return;
    }
  }
  if (blend_.active(t_next - blend_start_)) {
    blend_.Apply(*view_.body, t_next - blend_start_, dt, target_);
  } else {
    blend_.Stop();
  }
  sim.SetControllerTarget(c, target_);
}

bool Supervisor::ActiveTarget() {
  if (broken_[active_]) {
    failure_ = "failed before";
    return false;
  }
  try {
    pool_[active_].controller->Target(view_, target_);
  } catch (const std::exception& e) {
    failure_ = fmt::format("threw: {}", e.what());
    return false;
  }
  const auto finite = [](const Vec3& v) { return v.allFinite(); };
  bool ok = target_.bodies_w.size() == view_.body->bodies.size() &&
            target_.linear_velocities_w.size() == target_.bodies_w.size() &&
            target_.angular_velocities_w.size() == target_.bodies_w.size();
  for (std::size_t b = 0; ok && b < target_.bodies_w.size(); ++b) {
    ok = finite(target_.bodies_w[b].translation) &&
         target_.bodies_w[b].rotation.coeffs().allFinite() &&
         finite(target_.linear_velocities_w[b]) && finite(target_.angular_velocities_w[b]);
  }
  if (!ok) failure_ = "its target is not finite (or not of the character's bodies)";
  return ok;
}

template <typename Eligible>
int Supervisor::BestBid(Eligible eligible, controllers::Bid& best_bid) {
  int best = -1;
  for (int i = 0; i < pool_size(); ++i) {
    if (i == active_ || broken_[i] || !eligible(i)) continue;
    std::optional<controllers::Bid> bid;
    try {
      bid = pool_[i].controller->CanActivate(view_);
    } catch (const std::exception&) {
      broken_[i] = true;  // a controller that throws takes no character
      continue;
    }
    if (bid && bid->score < best_bid.score) {
      best = i;
      best_bid = *bid;
    }
  }
  return best;
}

bool Supervisor::Arbitrate(control::Simulation& sim, bool failed) {
  const controllers::Controller& active = *pool_[active_].controller;
  const ControllerStatus status = failed ? ControllerStatus::kFailed : active.Status(view_);
  if (status == ControllerStatus::kNominal) return interrupts_ && Interrupt(sim);
  // the active controller is done: the best bid among the others takes over (§2.4), but not the
  // dynamic controller it took over from in a D→D switch just now: two controllers whose post-
  // and pre-conditions meet both ways would hand the character back and forth every tick
  const ControllerSwitch* last = switches_.empty() ? nullptr : &switches_.back();
  const bool dynamic_now = active.mode() == ControlMode::kDynamic;
  const auto cycle = [&](int i) {
    return dynamic_now && last && last->transition == Transition::kDynamicToDynamic &&
           last->to == active_ && last->from == i && view_.time - last->time < kCycleWindow &&
           pool_[i].controller->mode() == ControlMode::kDynamic;
  };
  controllers::Bid best_bid;
  const int best = BestBid(
      [&](int i) {
        if (!cycle(i)) return true;
        if (view_.time - cycle_noted_ >= kCycleWindow) {
          cycle_noted_ = view_.time;
          sim.AddEvent({control::EventKind::kControllerCycle,
                        sim.time(),
                        sim.spec().characters[spec_.character].name,
                        fmt::format("{} would hand the character back to {} within {:.1f} s of "
                                    "taking it: refused",
                                    active.name(), pool_[i].controller->name(), kCycleWindow),
                        {{"from", active.name()}, {"to", pool_[i].controller->name()}}});
        }
        return false;
      },
      best_bid);
  if (best < 0) return false;  // nobody can take it: the active one keeps it
  Switch(sim, best, TransitionBetween(active.mode(), pool_[best].controller->mode()),
         fmt::format("{} {}; {} bids {:.3f}", active.name(),
                     status == ControllerStatus::kSucceeded ? "succeeded" : "failed",
                     pool_[best].controller->name(), best_bid.score),
         &best_bid);
  return true;
}

bool Supervisor::Interrupt(control::Simulation& sim) {
  // a reflex takes a kinematic character from a nominal controller (§2.6); the most urgent wins
  const controllers::Controller& active = *pool_[active_].controller;
  if (active.mode() != ControlMode::kKinematic) return false;
  controllers::Bid best_bid;
  const int best = BestBid([&](int i) { return pool_[i].controller->interrupts(); }, best_bid);
  if (best < 0) return false;
  Switch(sim, best, TransitionBetween(active.mode(), pool_[best].controller->mode()),
         fmt::format("{} interrupts {}; bids {:.3f}", pool_[best].controller->name(), active.name(),
                     best_bid.score),
         &best_bid);
  return true;
}

void Supervisor::Switch(control::Simulation& sim, int to, Transition transition, std::string reason,
                        const controllers::Bid* bid) {
  const int c = spec_.character;
  controllers::Controller& from = *pool_[active_].controller;
  controllers::Controller& next = *pool_[to].controller;
  const physics::CharacterState& state = sim.state(c);
  switches_.push_back({.time = sim.time(),
                       .from = active_,
                       .to = to,
                       .transition = transition,
                       .reason = reason,
                       .linear_momentum = state.linear_momentum,
                       .angular_momentum = state.angular_momentum});
  sim.AddEvent(
      {control::EventKind::kControllerSwitch,
       sim.time(),
       sim.spec().characters[c].name,
       fmt::format("{} {} -> {}: {}", TransitionName(transition), from.name(), next.name(), reason),
       {{"from", from.name()},
        {"to", next.name()},
        {"transition", TransitionName(transition)},
        {"reason", reason}}});
  // a handover is in the clips of a kinematic controller and its tracking one alone
  const bool paired = pool_[active_].follow_through == to || pool_[to].follow_through == active_;
  const std::optional<controllers::Handover> playing =
      paired ? from.Playing(view_.time) : std::nullopt;
  if (next.layers()) {
    // over the follow-through of what it interrupts, which goes on from where that was
    const int under = pool_[active_].follow_through;
    const std::optional<controllers::Handover> from_playing =
        under >= 0 ? from.Playing(view_.time) : std::nullopt;
    if (from_playing) pool_[under].controller->Activate(view_, *from_playing);
    next.Layer(from_playing ? pool_[under].controller.get() : nullptr);
  }
  if (bid) {
    next.Activate(view_, *bid);
  } else if (playing) {
    next.Activate(view_, *playing);
  } else {
    next.Activate(view_, controllers::Bid{});
  }
  active_ = to;
  sim.SetControllerName(c, next.name());
  // a controller that plays no motion (a protective one) has no target to judge a fall against
  sim.SetFallsByTarget(c, next.Playing(view_.time).has_value());
  if (next.mode() == ControlMode::kDynamic) {
    // the state goes on as it is: a kinematic character moved with its target's velocities
    if (const control::KdParams* kd = next.kd()) sim.SetKdParams(c, *kd);
    sim.SetDynamic(c, true);
    blend_.Stop();
    return;
  }
  // into a kinematic motion: blend from where the character is
  next.Target(view_, target_);
  blend_.Start(
      *view_.body, state.bodies, target_,
      transition == Transition::kKinematicToKinematic ? spec_.kk_blend_time : spec_.blend_time,
      spec_.blend);
  blend_start_ = sim.time();
  sim.SetDynamic(c, false);
}

std::string Supervisor::NameOf(const control::Simulation& sim,
                               const physics::ContactSide& other) const {
  switch (other.kind) {
    case physics::ContactSide::Kind::kGround:
      return "the ground";
    case physics::ContactSide::Kind::kObject:
      return sim.spec().objects[other.index].name;
    case physics::ContactSide::Kind::kCharacter:
      break;
  }
  return sim.spec().characters[other.index].name;
}

bool Supervisor::ActiveTouch(const control::Simulation& sim, const physics::ContactSide& other,
                             int body) const {
  const controllers::Controller& active = *pool_[active_].controller;
  const auto listed = [&](const std::string& n) {
    const auto p = active.passive();
    return std::find(spec_.passive.begin(), spec_.passive.end(), n) != spec_.passive.end() ||
           std::find(p.begin(), p.end(), n) != p.end();
  };
  switch (other.kind) {
    case physics::ContactSide::Kind::kGround:
      return !listed("ground") && !active.GroundIsPassive(body, sim.target(spec_.character));
    case physics::ContactSide::Kind::kObject:
      return !listed(sim.spec().objects[other.index].name);
    case physics::ContactSide::Kind::kCharacter:
      return other.index != spec_.character && !listed(sim.spec().characters[other.index].name);
  }
  return false;
}

void Supervisor::AfterStep(control::Simulation& sim) {
  const int c = spec_.character;
  const bool kinematic = pool_[active_].controller->mode() == ControlMode::kKinematic;
  std::string touched;
  for (const physics::Contact& k : sim.world().Contacts()) {
    for (const auto& [self, other] : {std::pair{k.a, k.b}, std::pair{k.b, k.a}}) {
      if (self.kind != physics::ContactSide::Kind::kCharacter || self.index != c) continue;
      if (!touched.empty()) break;
      // dynamic: every object is active (§2.6), but the ground it stands on is no disturbance
      const bool active = (kinematic || other.kind != physics::ContactSide::Kind::kGround) &&
                          ActiveTouch(sim, other, self.body);
      if (active) {
        touched = fmt::format("{} touches {}", sim.spec().characters[c].body.bodies[self.body].name,
                              NameOf(sim, other));
      }
    }
  }
  if (touched.empty()) return;
  last_touch_ = sim.time();
  if (!kinematic || pending_ >= 0) return;
  const int follow = pool_[active_].follow_through;
  if (follow < 0) return;
  UpdateView(sim, sim.time());  // the struck state
  UpdateFeatures();
  if (pool_[active_].controller->Absorbs(view_)) return;
  pending_ = follow;
  pending_reason_ = touched;
}

}  // namespace tandem::supervisor
