// The KD continuum on real captures: the acceptance figures of the physics/KD issue, measured on
// whole clips from ../shared/data/mocap.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "mocap_data.h"
#include "tandem/control/simulation.h"
#include "tandem/io/bvh.h"
#include "tandem/physics/world.h"

namespace tandem::control {
namespace {

CharacterSetup Capture(const std::string& name_part) {
  for (const auto& path : tandem::testing::MocapFiles()) {
    if (path.filename().string().find(name_part) == std::string::npos) continue;
    auto clip = io::ReadBvh(path);
    EXPECT_TRUE(clip.ok()) << clip.error().message();
    auto setup = PrepareCharacter("actor", clip->motion);
    EXPECT_TRUE(setup.ok()) << setup.error().message();
    return std::move(*setup);
  }
  ADD_FAILURE() << "no capture named like " << name_part;
  return {};
}

struct RunFigures {
  double mean = 0;  // [m] mean over steps of the per-step mean body error
  double max = 0;   // [m] max over steps and bodies
  bool fell = false;
  int divergences = 0;
  double fall_time = -1;  // [s] first time the pelvis was below 0.5 m
};

RunFigures Simulate(Simulation& sim, double duration) {
  RunFigures r;
  long steps = 0;
  while (sim.time() < duration - 1e-9) {
    sim.Step();
    const CharacterMetrics& m = sim.metrics(0);
    r.mean += m.tracking_error_mean;
    r.max = std::max(r.max, m.tracking_error_max);
    ++steps;
    if (r.fall_time < 0 && m.root_height < 0.5) r.fall_time = sim.time();
    for (const SimulationEvent& e : sim.TakeEvents()) r.divergences += e.kind == "divergence";
  }
  r.mean /= std::max(1L, steps);
  r.fell = sim.metrics(0).has_fallen;
  return r;
}

Simulation Make(CharacterSetup setup, std::vector<physics::ObjectSpec> objects = {},
                std::vector<AimedLaunch> launches = {}) {
  SimulationSpec spec;
  spec.characters.push_back(std::move(setup));
  spec.objects = std::move(objects);
  spec.aimed_launches = std::move(launches);
  auto sim = Simulation::Create(std::move(spec));
  EXPECT_TRUE(sim.ok()) << sim.error().message();
  return std::move(*sim);
}

// y = 1, default gains: mean <= 2 cm, max <= 6 cm over whole walk and kick clips; no fall.
class TrackingTest : public ::testing::TestWithParam<const char*> {};

TEST_P(TrackingTest, KinematicLimitTracksWholeClip) {
  CharacterSetup setup = Capture(GetParam());
  setup.kd.fixed_y = 1.0;
  const double duration = setup.motion.duration();
  Simulation sim = Make(std::move(setup));
  const RunFigures r = Simulate(sim, duration);
  RecordProperty("mean_cm", std::to_string(100 * r.mean));
  RecordProperty("max_cm", std::to_string(100 * r.max));
  EXPECT_LE(r.mean, 0.02);
  EXPECT_LE(r.max, 0.06);
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.divergences, 0);
}

INSTANTIATE_TEST_SUITE_P(WalkAndKick, TrackingTest,
                         ::testing::Values("cmu_07_01_walk", "bandai2_walk_normal",
                                           "bandai1_kick_normal"));

// Clean starts: on every shared capture the character starts with the kinetic energy the capture's
// own motion carries at its start time (within 1.5x), and that is the motion's, not a pasted
// pose's lead-in: at most 3x what it carries over its first 0.25 s, and 5 J (700 to 21 000 J
// before on the CMU Daz-friendly files, where a walk has 60).
TEST(CleanStartTest, StartsWithTheCapturesOwnKineticEnergy) {
  int checked = 0;
  double worst = 0;
  for (const auto& path : tandem::testing::MocapFiles()) {
    auto clip = io::ReadBvh(path);
    ASSERT_TRUE(clip.ok()) << clip.error().message();
    auto setup = PrepareCharacter("actor", clip->motion);
    if (!setup) continue;  // the parser fixtures have no body
    const anim::BodyModel body = setup->body;
    const anim::Motion motion = setup->motion;
    Simulation sim = Make(std::move(*setup));
    // what the motion carries over its first 0.25 s, by its median
    std::vector<double> energy;
    physics::KinematicTrack track;
    physics::KinematicState s;
    for (double t = 0; t <= std::min(0.25, motion.duration()); t += 1.0 / 60) {
      track.Sample(body, motion, t, s);
      energy.push_back(sim.world().KineticEnergy(0, s));
    }
    const double there = energy.front();
    std::nth_element(energy.begin(), energy.begin() + energy.size() / 2, energy.end());
    const double median = energy[energy.size() / 2];
    const double start = sim.metrics(0).kinetic_energy;
    EXPECT_LE(start, 1.5 * there) << path.filename();
    EXPECT_LE(start, 3 * median + 5.0) << path.filename();
    worst = std::max(worst, start / std::max(there, 1e-3));
    ++checked;
  }
  RecordProperty("worst_ratio", std::to_string(worst));
  EXPECT_GT(checked, 40);
}

// Past the motion's end its last pose is held standing still, tracked (y = 1) as well as the
// motion was: no drag from the last frames' velocities (8 cm before), and the end is an event.
class HeldEndTest : public ::testing::TestWithParam<const char*> {};

TEST_P(HeldEndTest, HoldsTheLastPoseAsWellAsTheClip) {
  CharacterSetup setup = Capture(GetParam());
  setup.kd.fixed_y = 1.0;
  setup.start = setup.motion.duration() - 0.5;
  Simulation sim = Make(std::move(setup));
  int ends = 0;
  double sum = 0, worst = 0;
  long steps = 0;
  while (sim.time() < 2.0) {
    sim.Step();
    for (const SimulationEvent& e : sim.TakeEvents()) ends += e.kind == "motion_end";
    sum += sim.metrics(0).tracking_error_mean;
    worst = std::max(worst, sim.metrics(0).tracking_error_max);
    ++steps;
  }
  RecordProperty("mean_cm", std::to_string(100 * sum / steps));
  RecordProperty("max_cm", std::to_string(100 * worst));
  EXPECT_EQ(ends, 1);
  EXPECT_NEAR(sim.totals(0).motion_end_time, 0.5, 0.002);
  EXPECT_LE(sum / steps, 0.02);
  EXPECT_LE(worst, 0.06);
  EXPECT_LE(sim.metrics(0).tracking_error_mean, 0.02) << "still held at the end";
}

INSTANTIATE_TEST_SUITE_P(Walks, HeldEndTest,
                         ::testing::Values("cmu_07_01_walk", "cmu_12_01_walk",
                                           "bandai2_walk_normal_001"));

// A looped walk carries its travel over from cycle to cycle (root motion): a minute of it at
// y = 1 tracks as well as one cycle does, with no jump at the seams (3.2 m of error before,
// the target teleported back to the start).
TEST(LoopTest, AMinuteOfALoopedWalk) {
  CharacterSetup setup = Capture("bandai2_walk-turn-left_normal_001");
  setup.kd.fixed_y = 1.0;
  setup.loop = true;
  const double cycle = setup.motion.duration();
  Simulation sim = Make(std::move(setup));
  const Vec3 start = sim.state(0).com;
  double sum = 0, worst = 0, turned = 0;
  long steps = 0;
  double last_heading = 0;
  while (sim.time() < 60.0) {
    sim.Step();
    sum += sim.metrics(0).tracking_error_mean;
    worst = std::max(worst, sim.metrics(0).tracking_error_max);
    ++steps;
    const Vec3 forward = sim.state(0).bodies.bodies_w[0].rotation * Vec3::UnitX();
    const double heading = std::atan2(forward.y(), forward.x());
    if (steps > 1) turned += std::remainder(heading - last_heading, 2 * kPi);
    last_heading = heading;
  }
  RecordProperty("mean_cm", std::to_string(100 * sum / steps));
  RecordProperty("max_cm", std::to_string(100 * worst));
  EXPECT_EQ(sim.MotionCycle(0, sim.time()), static_cast<int>(60.0 / cycle));
  EXPECT_LE(sum / steps, 0.02);
  EXPECT_LE(worst, 0.06);
  // a walk turning left turns on and on: about as much per cycle as the clip does
  EXPECT_GT(std::abs(turned), 2 * kPi) << "the heading was not carried over";
  EXPECT_GT((sim.state(0).com - start).head<2>().norm(), 0.5);
}

// y = 0 with the joint tracker only: joint torques cannot balance, the character falls in 3 s.
TEST(RagdollTest, JointTrackingAloneFalls) {
  CharacterSetup setup = Capture("bandai2_walk_normal");
  setup.kd.fixed_y = 0.0;
  Simulation sim = Make(std::move(setup));
  const RunFigures r = Simulate(sim, 3.0);
  EXPECT_GE(r.fall_time, 0.0) << "did not fall";
  EXPECT_LE(r.fall_time, 3.0);
}

// Support rule at alpha = 0.5 while walking, with the hit response on (its default): upright,
// a 1 kg ball at 6 m/s deflects the chest by >= 5 cm from where the same walk puts it without
// the ball, and tracking is back under 3 cm within 1 s.
struct HitFigures {
  double deflection = 0;       // [m] max chest distance from the ball-free run
  double recovered_error = 0;  // [m] mean body error 1 s after the impact
  bool fell = false;
  bool hit = false;
};

HitFigures BallToTheChest(double hit_time, bool hit_response) {
  const auto run = [&](bool with_ball, std::vector<Vec3>& chest, std::vector<double>& error) {
    CharacterSetup setup = Capture("bandai2_walk_normal");
    setup.kd.support.alpha = 0.5;
    setup.kd.hit_response.enabled = hit_response;
    const int thorax = setup.body.segment_to_body[static_cast<int>(anim::Segment::kThorax)];
    std::vector<physics::ObjectSpec> objects = {
        {.name = "ball",
         .size = Vec3(0.11, 0, 0),
         .mass = 1.0,
         .pose = Transform{Quat::Identity(), Vec3(20, 20, 0.11)}}};
    std::vector<AimedLaunch> launches;
    if (with_ball) {
      launches.push_back({.object = 0,
                          .time = hit_time,
                          .character = 0,
                          .segment = anim::Segment::kThorax,
                          .from = Vec3(1.2, 0, 0.2),
                          .speed = 6.0});
    }
    Simulation sim = Make(std::move(setup), objects, launches);
    bool fell = false;
    while (sim.time() < hit_time + 1.5) {
      sim.Step();
      chest.push_back(sim.world().GetCharacterState(0).com_positions_w[thorax]);
      error.push_back(sim.metrics(0).tracking_error_mean);
      fell = fell || sim.metrics(0).fallen;
    }
    return fell;
  };
  std::vector<Vec3> chest_free, chest_hit;
  std::vector<double> error_free, error_hit;
  HitFigures f;
  f.fell = run(false, chest_free, error_free);
  f.fell = run(true, chest_hit, error_hit) || f.fell;
  EXPECT_EQ(chest_free.size(), chest_hit.size());
  std::size_t impact = 0;
  for (std::size_t i = 0; i < std::min(chest_hit.size(), chest_free.size()); ++i) {
    const double d = (chest_hit[i] - chest_free[i]).norm();
    if (impact == 0 && d > 0.005) impact = i;
    f.deflection = std::max(f.deflection, d);
  }
  f.hit = impact > 0;
  f.recovered_error = error_hit[std::min(impact + 1000, error_hit.size() - 1)];  // 1 ms steps
  return f;
}

TEST(SupportRuleTest, BallToTheChestDeflectsAndRecovers) {
  const HitFigures f = BallToTheChest(1.5, true);
  RecordProperty("deflection_cm", std::to_string(100 * f.deflection));
  RecordProperty("recovered_error_cm", std::to_string(100 * f.recovered_error));
  ASSERT_TRUE(f.hit) << "the ball never reached the chest";
  EXPECT_FALSE(f.fell);
  EXPECT_GE(f.deflection, 0.05);
  EXPECT_LT(f.recovered_error, 0.03);
}

// Without the hit response the support rule alone shrugs the ball off (measured 2.0 cm): the
// joint tracker, which y does not scale, holds the trunk. This is why the response exists.
TEST(SupportRuleTest, WithoutHitResponseTheChestBarelyMoves) {
  const HitFigures f = BallToTheChest(1.5, false);
  RecordProperty("deflection_cm", std::to_string(100 * f.deflection));
  ASSERT_TRUE(f.hit);
  EXPECT_FALSE(f.fell);
  EXPECT_LT(f.deflection, 0.03);
}

// Stable PD in the composed controller: joint tracking alone (y = 0, 0.5 s of a walk) with the
// joint gains scaled up 20x. Explicit PD chatters at those gains (the strength clamp keeps it
// from diverging outright); stable PD tracks better than at the default gains.
RunFigures JointTrackingWithGains(TrackerKind kind, double gain_scale) {
  CharacterSetup setup = Capture("bandai2_walk_normal");
  setup.kd.fixed_y = 0.0;
  setup.kd.tracker_kind = kind;
  setup.kd.tracker.k_q *= gain_scale;
  setup.kd.tracker.d_q *= gain_scale;
  Simulation sim = Make(std::move(setup));
  return Simulate(sim, 0.5);
}

TEST(StablePdTest, HoldsJointGainsThatExplicitPdCannot) {
  const RunFigures pd = JointTrackingWithGains(TrackerKind::kPd, 1.0);
  const RunFigures pd_stiff = JointTrackingWithGains(TrackerKind::kPd, 20.0);
  const RunFigures spd = JointTrackingWithGains(TrackerKind::kStablePd, 1.0);
  const RunFigures spd_stiff = JointTrackingWithGains(TrackerKind::kStablePd, 20.0);
  RecordProperty("pd_max_cm", std::to_string(100 * pd.max));
  RecordProperty("pd_stiff_max_cm", std::to_string(100 * pd_stiff.max));
  RecordProperty("spd_max_cm", std::to_string(100 * spd.max));
  RecordProperty("spd_stiff_max_cm", std::to_string(100 * spd_stiff.max));
  // measured: explicit 11.1 cm -> 37.8 cm when stiffened; stable 6.1 cm -> 4.6 cm (the body
  // falls, y = 0: the figures move by centimetres with millimetres of the feet's geometry, the
  // ratios do not)
  EXPECT_GT(pd_stiff.max, 3 * pd.max);
  EXPECT_LT(spd_stiff.max, spd.max);
  EXPECT_LT(spd_stiff.max, 0.06);
  EXPECT_EQ(spd_stiff.divergences, 0);
}

// Randomised scenes within the documented ranges: no crash, nothing non-finite, every
// divergence caught and reported.
TEST(RandomSceneTest, ThousandScenesStayFinite) {
  const CharacterSetup base = Capture("cmu_07_01_walk");
  std::mt19937 rng(2026);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  int divergences = 0;
  for (int scene = 0; scene < 1000; ++scene) {
    CharacterSetup setup = base;
    setup.body.total_mass = uniform(30, 150);
    for (anim::Body& b : setup.body.bodies) b.mass *= setup.body.total_mass / 70.0;
    setup.start = uniform(0, setup.motion.duration());
    setup.kd.support.alpha = uniform(0, 1);
    if (scene % 3 == 0) setup.kd.fixed_y = uniform(0, 1);
    setup.kd.uniform.k_p = uniform(1e2, 1e5);
    setup.kd.uniform.d_p = uniform(0, 2e3);
    setup.kd.tracker.k_q = uniform(10, 2000);
    setup.kd.tracker.d_q = uniform(0, 200);
    setup.kd.strength_scale = uniform(0.1, 5);
    const double mass = uniform(0.1, 20);
    std::vector<physics::ObjectSpec> objects = {
        {.name = "ball",
         .size = Vec3(uniform(0.03, 0.3), 0, 0),
         .mass = mass,
         .pose = Transform{Quat::Identity(), Vec3(30, 0, 1)},
         .launches = {{.time = 0.0,
                       .position = Vec3(uniform(-1, 1), uniform(-1, 1), 1.5),
                       .velocity = Vec3(uniform(-30, 30), uniform(-30, 30), uniform(-30, 0))}}}};
    Simulation sim = Make(std::move(setup), objects);
    for (int step = 0; step < 20; ++step) {
      sim.Step();
      for (const SimulationEvent& e : sim.TakeEvents()) divergences += e.kind == "divergence";
    }
    const CharacterMetrics& m = sim.metrics(0);
    ASSERT_TRUE(std::isfinite(m.tracking_error_mean) && std::isfinite(m.kinetic_energy) &&
                std::isfinite(m.root_height))
        << "scene " << scene;
    const anim::Pose pose = sim.SimulatedPose(0);
    for (const Quat& q : pose.rotations) ASSERT_TRUE(q.coeffs().allFinite()) << "scene " << scene;
    ASSERT_TRUE(sim.world().ObjectPose(0).translation.allFinite()) << "scene " << scene;
  }
  RecordProperty("divergences", std::to_string(divergences));
}

}  // namespace
}  // namespace tandem::control
