// The supervisor's transitions on the project's own walk (examples/walk_wave.bvh): a kinematic
// walker on a passive floor, a ball that switches it to dynamic control, the momentum across the
// switch, the blend back to the clip, and determinism.
#include "tandem/supervisor/supervisor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "mocap_data.h"
#include "tandem/controllers/clip_controller.h"
#include "tandem/controllers/registry.h"
#include "tandem/io/bvh.h"

namespace tandem::supervisor {
namespace {

const anim::Motion& Walk() {
  static const anim::Motion walk = [] {
    auto bvh = io::ReadBvh(testing::SourceDir() / "examples" / "walk_wave.bvh");
    EXPECT_TRUE(bvh.ok());
    return bvh->motion;
  }();
  return walk;
}

struct Scene {
  control::Simulation sim;
  const Supervisor* supervisor = nullptr;
};

// The project's walker alone in a simulation, under the KD controller with the support rule at
// `alpha` (unset: the default), or kinematic.
std::optional<control::Simulation> WalkerSimulation(
    std::optional<double> alpha = std::nullopt,
    control::ControllerKind kind = control::ControllerKind::kKd) {
  auto setup = control::PrepareCharacter("walker", Walk());
  if (!setup.ok()) return std::nullopt;
  if (alpha) setup->kd.support.alpha = *alpha;
  setup->controller = kind;
  control::SimulationSpec spec;
  spec.characters.push_back(std::move(*setup));
  auto sim = control::Simulation::Create(std::move(spec));
  if (!sim.ok()) return std::nullopt;
  return std::move(*sim);
}

// A supervised walker; with `ball_mass` > 0 a ball thrown at its chest at 1.5 s.
Scene MakeScene(double ball_mass) {
  auto setup = control::PrepareCharacter("walker", Walk());
  EXPECT_TRUE(setup.ok());
  setup->kd.support.alpha = 0.5;
  control::SimulationSpec spec;
  spec.characters.push_back(std::move(*setup));
  if (ball_mass > 0) {
    spec.objects.push_back(
        physics::ObjectSpec{.name = "ball",
                            .size = Vec3(0.11, 0, 0),
                            .mass = ball_mass,
                            .pose = Transform{Quat::Identity(), Vec3(5, 5, 0.11)}});
    spec.aimed_launches.push_back(
        {.object = 0, .time = 1.5, .character = 0, .from = Vec3(1.5, 0, 0.2), .speed = 6});
  }
  auto sim = control::Simulation::Create(std::move(spec));
  EXPECT_TRUE(sim.ok());
  controllers::ControllerConfig config{.name = "walk",
                                       .clips = {sim->spec().characters[0].motion},
                                       .loop = true,
                                       .kd = *sim->kd_params(0)};
  auto entries =
      controllers::DefaultControllerRegistry().Create(config, sim->spec().characters[0].body);
  EXPECT_TRUE(entries.ok());
  auto sup = Supervisor::Create({.character = 0}, std::move(*entries), *sim);
  EXPECT_TRUE(sup.ok()) << sup.error().message();
  Scene scene{std::move(*sim)};
  scene.supervisor = static_cast<const Supervisor*>(&scene.sim.AddHook(std::move(*sup)));
  return scene;
}

bool TouchesObject(const control::Simulation& sim) {
  for (const physics::Contact& k : sim.world().Contacts()) {
    for (const auto& [self, other] : {std::pair{k.a, k.b}, std::pair{k.b, k.a}}) {
      if (self.kind == physics::ContactSide::Kind::kCharacter &&
          other.kind == physics::ContactSide::Kind::kObject) {
        return true;
      }
    }
  }
  return false;
}

TEST(SupervisorTest, APassiveFloorNeverSwitchesAKinematicWalker) {
  Scene s = MakeScene(0);
  long dynamic_steps = 0, ground_contacts = 0;
  while (s.sim.time() < 10.0) {
    s.sim.Step();
    dynamic_steps += s.sim.dynamic(0);
    ground_contacts += s.sim.metrics(0).contacts > 0;
  }
  EXPECT_TRUE(s.supervisor->switches().empty());
  EXPECT_EQ(dynamic_steps, 0);
  EXPECT_GT(ground_contacts, 5000);  // it did walk on the floor: the floor is passive to it
  EXPECT_EQ(s.supervisor->active().name(), "walk");
  // looped with its travel carried over: it has walked on, not back to the start
  EXPECT_GT(s.sim.state(0).com.head<2>().norm(), 5.0);
}

// The ball's first touch switches the walker at the next step, and the momentum it carries into
// physics is what it had plus what the touch (and gravity, and the ground) gave it.
TEST(SupervisorTest, AnActiveTouchSwitchesWithinOneStepAndKeepsMomentum) {
  Scene s = MakeScene(1.0);
  const double dt = s.sim.spec().timestep;
  const double mass = s.sim.spec().characters[0].body.total_mass;
  Vec3 p0 = Vec3::Zero(), l0 = Vec3::Zero();
  while (s.sim.time() < 3.0 && !TouchesObject(s.sim)) {
    p0 = s.sim.state(0).linear_momentum;
    l0 = s.sim.state(0).angular_momentum;
    s.sim.Step();
  }
  ASSERT_TRUE(TouchesObject(s.sim)) << "the ball never arrived";
  ASSERT_FALSE(s.sim.dynamic(0));
  const double touch = s.sim.time();
  // external impulse over the touching step and the next (the first dynamic one): contacts,
  // gravity, and the KD servos' residual support
  Vec3 impulse = Vec3::Zero(), angular_impulse = Vec3::Zero(), ball = Vec3::Zero();
  const auto add_step = [&] {
    const Vec3 com = s.sim.state(0).com;
    for (const physics::Contact& k : s.sim.world().Contacts()) {
      for (const auto& [self, sign] : {std::pair{k.a, -1.0}, std::pair{k.b, 1.0}}) {
        if (self.kind != physics::ContactSide::Kind::kCharacter || self.index != 0) continue;
        impulse += sign * k.force_w * dt;
        const physics::ContactSide& other = sign > 0 ? k.a : k.b;
        if (other.kind == physics::ContactSide::Kind::kObject) ball += sign * k.force_w * dt;
        angular_impulse += (k.position_w - com).cross(sign * k.force_w) * dt;
      }
    }
    impulse += mass * s.sim.spec().gravity * dt + s.sim.metrics(0).residual_force * dt;
    angular_impulse += s.sim.metrics(0).residual_torque * dt;
  };
  add_step();
  s.sim.Step();
  add_step();
  ASSERT_EQ(s.supervisor->switches().size(), 1u);
  const ControllerSwitch& w = s.supervisor->switches()[0];
  EXPECT_EQ(w.transition, Transition::kKinematicToDynamic);
  EXPECT_NEAR(w.time, touch, 0.5 * dt);  // decided at the touching step
  EXPECT_TRUE(s.sim.dynamic(0));         // the very next step was physics
  EXPECT_EQ(s.supervisor->active().name(), "walk.tracking");
  const Vec3 p2 = s.sim.state(0).linear_momentum, l2 = s.sim.state(0).angular_momentum;
  EXPECT_LT((p2 - (p0 + impulse)).norm(), 0.01 * p0.norm())
      << "p0 " << p0.transpose() << " impulse " << impulse.transpose() << " p2 " << p2.transpose();
  EXPECT_LT((l2 - (l0 + angular_impulse)).norm(), 0.01 * std::max(l0.norm(), 1.0))
      << "l0 " << l0.transpose() << " l2 " << l2.transpose();
  // and the touch did reach the character: the ball's impulse is in it
  EXPECT_GT(ball.norm(), 0.05);
}

// A light touch is followed through, the character settles on the clip and is handed back to it
// with a blend that moves no body faster than the two motions it joins (plus 1 cm a frame).
TEST(SupervisorTest, TheWalkerReturnsToItsClipWithoutAPop) {
  Scene s = MakeScene(0.01);
  const anim::BodyModel& body = s.sim.spec().characters[0].body;
  const int n = body.num_bodies();
  const double frame = 1.0 / 30;
  std::vector<std::vector<Vec3>> frames;  // body positions at 30 Hz
  std::vector<double> times;
  double next = 0;
  while (s.sim.time() < 5.0) {
    s.sim.Step();
    if (s.sim.time() + 1e-9 >= next) {
      std::vector<Vec3> f;
      for (int b = 0; b < n; ++b) f.push_back(s.sim.state(0).bodies.bodies_w[b].translation);
      frames.push_back(std::move(f));
      times.push_back(s.sim.time());
      next += frame;
    }
  }
  const auto& switches = s.supervisor->switches();
  ASSERT_GE(switches.size(), 2u);
  EXPECT_EQ(switches[0].transition, Transition::kKinematicToDynamic);
  EXPECT_EQ(switches[1].transition, Transition::kDynamicToKinematic);
  EXPECT_EQ(s.supervisor->active().name(), "walk");
  const double start = switches[1].time, end = start + s.supervisor->spec().blend_time;
  // the clip's own speed per frame over the window, and the dynamic character's before it
  const auto& clip = static_cast<const controllers::ClipController&>(s.supervisor->active());
  const controllers::ClipLibrary& lib = clip.library();
  physics::KinematicTrack track;
  physics::KinematicState a, b;
  std::vector<double> fastest(n, 0.0);
  for (double t = start; t < end; t += frame) {
    const controllers::Handover h0 = *clip.Playing(t), h1 = *clip.Playing(t + frame);
    track.Sample(body, lib.clips[h0.clip], h0.clip_time, a);
    track.Sample(body, lib.clips[h1.clip], h1.clip_time, b);
    for (int k = 0; k < n; ++k) {
      fastest[k] = std::max(fastest[k], (h1.placement.Apply(b.bodies_w[k].translation) -
                                         h0.placement.Apply(a.bodies_w[k].translation))
                                            .norm());
    }
  }
  for (std::size_t f = 1; f < frames.size(); ++f) {
    if (times[f] < start - 0.5 || times[f] >= start) continue;
    for (int k = 0; k < n; ++k) {
      fastest[k] = std::max(fastest[k], (frames[f][k] - frames[f - 1][k]).norm());
    }
  }
  int checked = 0;
  for (std::size_t f = 1; f < frames.size(); ++f) {
    if (times[f - 1] < start || times[f] > end) continue;
    ++checked;
    for (int k = 0; k < n; ++k) {
      EXPECT_LE((frames[f][k] - frames[f - 1][k]).norm(), fastest[k] + 0.01)
          << body.bodies[k].name << " at " << times[f] << " s";
    }
  }
  EXPECT_GE(checked, 10);
}

// A user's request hands the walker to its tracking controller at the next step, following the
// walk from where it was, and back to the walk's clip.
TEST(SupervisorTest, ARequestSwitchesAtTheNextStep) {
  Scene s = MakeScene(0);
  Supervisor& sup = const_cast<Supervisor&>(*s.supervisor);
  while (s.sim.time() < 0.5) s.sim.Step();
  sup.Request(1, "user");
  s.sim.Step();
  EXPECT_TRUE(s.sim.dynamic(0));
  ASSERT_EQ(sup.switches().size(), 1u);
  EXPECT_EQ(sup.switches()[0].transition, Transition::kKinematicToDynamic);
  EXPECT_EQ(sup.switches()[0].reason, "user");
  const controllers::Handover h = *sup.active().Playing(s.sim.time());
  EXPECT_NEAR(h.clip_time, 0.5 + s.sim.spec().timestep, 0.002);  // the walk goes on from 0.5 s
  while (s.sim.time() < 0.8) s.sim.Step();
  EXPECT_LT(s.sim.metrics(0).tracking_error_mean, 0.03);
  sup.Request(0, "user");
  s.sim.Step();
  EXPECT_FALSE(s.sim.dynamic(0));
  EXPECT_EQ(sup.switches().back().transition, Transition::kDynamicToKinematic);
  EXPECT_TRUE(sup.blending(s.sim.time()));
}

// The physics puts a diverged character back on its target, kinematic; the supervisor decides
// what follows: its dynamic controller has failed, and the walk, which matches the target the
// character was put on, takes it (D→K), so supervisor and physics agree on the character's mode.
TEST(SupervisorTest, ADivergenceIsTheSupervisorsToDecideOn) {
  Scene s = MakeScene(0);
  Supervisor& sup = const_cast<Supervisor&>(*s.supervisor);
  while (s.sim.time() < 0.5) s.sim.Step();
  sup.Request(1, "user");  // walk.tracking: dynamic
  while (s.sim.time() < 0.6) s.sim.Step();
  ASSERT_TRUE(s.sim.dynamic(0));
  s.sim.TakeEvents();
  // a blow no simulation survives: 10^8 N on the pelvis for one step
  s.sim.world().ApplyBodyForce(0, 0, Vec3(0, 0, 1e8));
  s.sim.Step();
  s.sim.Step();
  bool diverged = false, failed = false;
  for (const control::SimulationEvent& e : s.sim.TakeEvents()) {
    diverged |= e.kind == control::EventKind::kDivergence;
    failed |= e.kind == control::EventKind::kControllerFailed &&
              e.detail.starts_with("walk.tracking: the physics diverged");
  }
  EXPECT_TRUE(diverged);
  EXPECT_TRUE(failed);
  EXPECT_EQ(sup.active().name(), "walk");
  EXPECT_EQ(sup.switches().back().transition, Transition::kDynamicToKinematic);
  EXPECT_FALSE(s.sim.dynamic(0));
  while (s.sim.time() < 1.5) s.sim.Step();
  EXPECT_EQ(sup.active().name(), "walk");
  for (const Transform& b : s.sim.state(0).bodies.bodies_w) EXPECT_TRUE(b.translation.allFinite());
}

// A controller whose target is not finite: failed by the supervisor, the walk takes over.
class NanController final : public controllers::Controller {
 public:
  const std::string& name() const override { return name_; }
  controllers::ControlMode mode() const override { return controllers::ControlMode::kKinematic; }
  std::optional<controllers::Bid> CanActivate(const controllers::CharacterView&) const override {
    return controllers::Bid{.score = 0};
  }
  void Activate(const controllers::CharacterView&, const controllers::Bid&) override {}
  void Target(const controllers::CharacterView& view, physics::KinematicState& out) override {
    out = view.state->bodies;
    out.bodies_w[3].translation.x() = std::nan("");
  }
  controllers::ControllerStatus Status(const controllers::CharacterView&) const override {
    return controllers::ControllerStatus::kNominal;
  }

 private:
  std::string name_ = "nan";
};

TEST(SupervisorTest, AControllerThatGivesNaNIsFailedNotTheRun) {
  auto sim = WalkerSimulation();
  ASSERT_TRUE(sim);
  std::vector<PoolEntry> pool;
  pool.push_back({std::make_unique<NanController>(), -1});
  controllers::ControllerConfig config{
      .name = "walk", .clips = {sim->spec().characters[0].motion}, .kd = *sim->kd_params(0)};
  auto entries =
      controllers::DefaultControllerRegistry().Create(config, sim->spec().characters[0].body);
  ASSERT_TRUE(entries.ok());
  for (auto& e : *entries) {
    if (e.follow_through >= 0) e.follow_through += 1;
    pool.push_back(std::move(e));
  }
  auto sup = Supervisor::Create({.character = 0, .start = "nan"}, std::move(pool), *sim);
  ASSERT_TRUE(sup.ok()) << sup.error().message();
  const Supervisor& s = static_cast<const Supervisor&>(sim->AddHook(std::move(*sup)));
  for (int i = 0; i < 200; ++i) sim->Step();
  EXPECT_EQ(s.active().name(), "walk");
  bool failed = false;
  for (const control::SimulationEvent& e : sim->TakeEvents()) {
    failed = failed ||
             (e.kind == control::EventKind::kControllerFailed && e.detail.starts_with("nan: "));
  }
  EXPECT_TRUE(failed);
  for (const Transform& b : sim->state(0).bodies.bodies_w) {
    EXPECT_TRUE(b.translation.allFinite());
  }
  EXPECT_LT(sim->metrics(0).tracking_error_mean, 0.01);
}

// A controller that holds the character where it is and is done at once: kinematic, it has
// failed (the supervisor must hand over); dynamic, it has succeeded and always bids.
class DoneController final : public controllers::Controller {
 public:
  DoneController(std::string name, controllers::ControlMode mode)
      : name_(std::move(name)), mode_(mode) {}
  const std::string& name() const override { return name_; }
  controllers::ControlMode mode() const override { return mode_; }
  std::optional<controllers::Bid> CanActivate(const controllers::CharacterView&) const override {
    if (mode_ == controllers::ControlMode::kKinematic) return std::nullopt;
    return controllers::Bid{.score = 0};
  }
  void Activate(const controllers::CharacterView&, const controllers::Bid&) override {}
  void Target(const controllers::CharacterView& view, physics::KinematicState& out) override {
    out = view.state->bodies;
  }
  controllers::ControllerStatus Status(const controllers::CharacterView&) const override {
    return mode_ == controllers::ControlMode::kKinematic
               ? controllers::ControllerStatus::kFailed
               : controllers::ControllerStatus::kSucceeded;
  }

 private:
  std::string name_;
  controllers::ControlMode mode_;
};

// Two dynamic controllers whose post-conditions meet each other's pre-conditions would hand the
// character back and forth at every arbitration; the supervisor refuses the switch straight back
// (event controller_cycle) and the second keeps it.
TEST(SupervisorTest, ACycleOfDynamicControllersIsRefused) {
  auto sim = WalkerSimulation();
  ASSERT_TRUE(sim);
  std::vector<PoolEntry> pool;
  pool.push_back({std::make_unique<DoneController>("start", controllers::ControlMode::kKinematic)});
  pool.push_back({std::make_unique<DoneController>("ping", controllers::ControlMode::kDynamic)});
  pool.push_back({std::make_unique<DoneController>("pong", controllers::ControlMode::kDynamic)});
  auto sup = Supervisor::Create({.character = 0}, std::move(pool), *sim);
  ASSERT_TRUE(sup.ok()) << sup.error().message();
  const Supervisor& s = static_cast<const Supervisor&>(sim->AddHook(std::move(*sup)));
  for (int i = 0; i < 500; ++i) sim->Step();
  ASSERT_EQ(s.switches().size(), 2u);
  EXPECT_EQ(s.switches()[1].transition, Transition::kDynamicToDynamic);
  int cycles = 0;
  for (const control::SimulationEvent& e : sim->TakeEvents())
    cycles += e.kind == control::EventKind::kControllerCycle;
  EXPECT_EQ(cycles, 1);  // noted once per second, not every tick
}

// The balance controller, asked to take the walker mid-stride, holds a stance under the support
// rule: the character stays up and comes to rest, the controller succeeds, and then the walk bids
// by Eq. 1 and takes it back (D→K).
TEST(SupervisorTest, TheBalanceControllerHoldsAStance) {
  auto sim = WalkerSimulation(0.5);
  ASSERT_TRUE(sim);
  const anim::BodyModel& body = sim->spec().characters[0].body;
  const controllers::ControllerRegistry registry = controllers::DefaultControllerRegistry();
  auto walk = registry.Create({.name = "walk",
                               .clips = {sim->spec().characters[0].motion},
                               .loop = true,
                               .kd = *sim->kd_params(0)},
                              body);
  auto balance = registry.Create(
      {.name = "balance", .type = "balance", .threshold = 0.5, .kd = *sim->kd_params(0)}, body);
  ASSERT_TRUE(walk.ok() && balance.ok());
  std::vector<PoolEntry> pool = std::move(*walk);
  for (PoolEntry& e : *balance) pool.push_back(std::move(e));
  auto sup = Supervisor::Create({.character = 0}, std::move(pool), *sim);
  ASSERT_TRUE(sup.ok()) << sup.error().message();
  Supervisor& s = static_cast<Supervisor&>(sim->AddHook(std::move(*sup)));
  while (sim->time() < 0.5) sim->Step();
  s.Request(2, "user");
  double lowest = 1e9, slowest = 1e9;  // [m] pelvis, [m/s] centre of mass while balancing
  while (sim->time() < 3.5) {
    sim->Step();
    if (s.active().name() != "balance") continue;
    lowest = std::min(lowest, sim->state(0).bodies.bodies_w[0].translation.z());
    slowest = std::min(slowest, sim->state(0).linear_momentum.norm() / body.total_mass);
  }
  ASSERT_EQ(s.switches().size(), 2u);
  EXPECT_EQ(s.switches()[0].to, 2);
  EXPECT_EQ(s.switches()[1].transition, Transition::kDynamicToKinematic);
  EXPECT_NE(s.switches()[1].reason.find("balance succeeded"), std::string::npos)
      << s.switches()[1].reason;
  EXPECT_GE(s.switches()[1].time - s.switches()[0].time, 1.0);  // still for settle_time
  EXPECT_FALSE(sim->metrics(0).has_fallen);
  EXPECT_GT(lowest, 0.8 * anim::StandingPelvisHeight(body));
  EXPECT_LT(slowest, 0.1);
}

TEST(SupervisorTest, RerunsAreIdentical) {
  const auto run = [] {
    Scene s = MakeScene(1.0);
    while (s.sim.time() < 2.5) s.sim.Step();
    return s.sim.state(0).bodies.bodies_w;
  };
  const auto a = run(), b = run();
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].translation, b[k].translation);
    EXPECT_EQ(a[k].rotation.coeffs(), b[k].rotation.coeffs());
  }
}

TEST(SupervisorTest, RefusesABadPool) {
  auto sim = WalkerSimulation(std::nullopt, control::ControllerKind::kKinematic);
  ASSERT_TRUE(sim);
  auto none = Supervisor::Create({.character = 0}, {}, *sim);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().why.find("controller = \"kd\""), std::string::npos) << none.error().why;
  EXPECT_FALSE(Supervisor::Create({.character = 3}, {}, *sim).ok());

  controllers::ControllerConfig config{.name = "walk", .type = "cartwheel", .where = "x.toml:3"};
  auto unknown =
      controllers::DefaultControllerRegistry().Create(config, sim->spec().characters[0].body);
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().where, "x.toml:3");
  EXPECT_NE(unknown.error().why.find("known: balance, clip, motion, protective, reflex"),
            std::string::npos)
      << unknown.error().why;
}

}  // namespace
}  // namespace tandem::supervisor
