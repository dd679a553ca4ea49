// The KD continuum on real captures: the acceptance figures of the physics/KD issue, measured on
// whole clips from ../shared/data/mocap.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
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
    for (const SimulationEvent& e : sim.TakeEvents())
      r.divergences += e.kind == EventKind::kDivergence;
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

// y = 1, default gains: mean <= 2 cm, max <= 6 cm over whole walk and kick clips (the issue's
// bounds; measured 0.26-0.31 cm and 2.3-3.9 cm, pinned at about twice the mean); no fall.
class TrackingTest : public ::testing::TestWithParam<const char*> {};

TEST_P(TrackingTest, KinematicLimitTracksWholeClip) {
  CharacterSetup setup = Capture(GetParam());
  setup.kd.fixed_y = 1.0;
  const double duration = setup.motion.duration();
  Simulation sim = Make(std::move(setup));
  const RunFigures r = Simulate(sim, duration);
  RecordProperty("mean_cm", std::to_string(100 * r.mean));
  RecordProperty("max_cm", std::to_string(100 * r.max));
  EXPECT_LE(r.mean, 0.006);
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
    for (const SimulationEvent& e : sim.TakeEvents()) ends += e.kind == EventKind::kMotionEnd;
    sum += sim.metrics(0).tracking_error_mean;
    worst = std::max(worst, sim.metrics(0).tracking_error_max);
    ++steps;
  }
  RecordProperty("mean_cm", std::to_string(100 * sum / steps));
  RecordProperty("max_cm", std::to_string(100 * worst));
  EXPECT_EQ(ends, 1);
  EXPECT_NEAR(sim.totals(0).motion_end_time, 0.5, 0.002);
  EXPECT_LE(sum / steps, 0.006);  // measured 0.14-0.30 cm (max 1.9-3.8 cm)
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
  EXPECT_LE(sum / steps, 0.006);  // measured 0.25 cm
  EXPECT_LE(worst, 0.045);        // measured 2.2 cm
  // a walk turning left turns on and on: about as much per cycle as the clip does
  EXPECT_GT(std::abs(turned), 2 * kPi) << "the heading was not carried over";
  EXPECT_GT((sim.state(0).com - start).head<2>().norm(), 0.5);
}

// Physically honest walks (examples/ball_hit.toml's controller, alpha = 0.5, through the
// supports), one of each rig family, over its own length (at most 4 s): the feet on the floor
// where the capture's are (within 2 cm in 80 % of the capture's stance, about a centimetre above
// it on average), what held the character up that was not its feet (the residual) under 10 % of
// its weight, and upright. Each bound is near what that walk measured (docs/kd-control.md has
// every shared walk's).
struct HonestWalk {
  const char* capture;
  double contact;         // least share of the capture's stance the foot was within 2 cm
  double height;          // [m] largest mean height of the foot over it
  double residual_share;  // largest residual impulse over weight times duration
};

class HonestWalkTest : public ::testing::TestWithParam<HonestWalk> {};

TEST_P(HonestWalkTest, FeetOnTheFloorAndLittleResidualSupport) {
  CharacterSetup setup = Capture(GetParam().capture);
  setup.kd.support.alpha = 0.5;
  const double duration = std::min(setup.motion.duration(), 4.0);
  const double weight = setup.body.total_mass * 9.81;
  Simulation sim = Make(std::move(setup));
  while (sim.time() < duration - 1e-9) sim.Step();
  const CharacterTotals& t = sim.totals(0);
  const double share = t.residual_impulse / (weight * t.time);
  RecordProperty("residual_share", std::to_string(share));
  for (int side = 0; side < 2; ++side) {
    const double stance = static_cast<double>(t.target_stance_steps[side]);
    ASSERT_GT(stance, 100) << side;
    const double contact = t.stance_contact_steps[side] / stance;
    const double height = t.stance_height_sum[side] / stance;
    RecordProperty(side == 0 ? "contact_left" : "contact_right", std::to_string(contact));
    RecordProperty(side == 0 ? "stance_height_left_cm" : "stance_height_right_cm",
                   std::to_string(100 * height));
    EXPECT_GE(contact, GetParam().contact) << side;
    EXPECT_LE(height, GetParam().height) << side;  // a resting foot stands on the 3 mm margin
  }
  EXPECT_LE(share, GetParam().residual_share);
  EXPECT_FALSE(sim.metrics(0).has_fallen);
}

// measured: contact 100 / 97 / 99 / 99 %, height 0.2 / 0.1 / 0.2 / 0.4 cm, residual 0.6 / 0.5 /
// 0.0 / 0.1 % (CMU 43-joint, CMU 31-joint, Bandai, CMU 31-joint at 30 fps)
INSTANTIATE_TEST_SUITE_P(RigFamilies, HonestWalkTest,
                         ::testing::Values(HonestWalk{"cmu_07_01_walk", 0.9, 0.005, 0.02},
                                           HonestWalk{"cmu_12_01_walk", 0.9, 0.004, 0.02},
                                           HonestWalk{"bandai2_walk_normal_001", 0.9, 0.005, 0.01},
                                           HonestWalk{"cmu_18_01_walk", 0.9, 0.008, 0.01}));

// A capture whose support is not in the scene (the iClone dangle hangs from a bar there is not)
// is not held up: touching nothing, nothing but its joints acts on it (through the supports) and
// it falls; with airborne = hold it is held from outside, and the residual says by what.
TEST(UnsupportedTest, ACaptureWhoseBarIsMissingFalls) {
  for (bool hold : {false, true}) {
    CharacterSetup setup = Capture("cmu_01_14_playground_climb_jumpdown_dangle_iclone");
    if (hold) setup.kd.max_unsupported_time = std::numeric_limits<double>::infinity();
    const double weight = setup.body.total_mass * 9.81;
    Simulation sim = Make(std::move(setup));
    int released = 0;
    while (sim.time() < 6.0) {
      sim.Step();
      for (const SimulationEvent& e : sim.TakeEvents())
        released += e.kind == EventKind::kUnsupported;
    }
    const CharacterTotals& t = sim.totals(0);
    RecordProperty(hold ? "held_residual_share" : "residual_share",
                   std::to_string(t.residual_impulse / (weight * t.time)));
    EXPECT_EQ(sim.metrics(0).has_fallen, !hold) << hold;
    if (hold) {
      EXPECT_EQ(released, 0);
    }
    EXPECT_GT(t.unsupported_time, hold ? 4.0 : 0.3);
    if (hold) {
      EXPECT_GT(t.residual_impulse, 0.5 * weight * t.time) << "held by something";
    }
  }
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

// Support rule at alpha = 0.5 while walking, with the hit response on (its default): a 1 kg ball
// at 6 m/s to the chest, wherever in the gait it strikes (double and single support, early and
// late in the take), never fells the character; it deflects the chest from where the same walk
// puts it without the ball by 2.5 to 7.3 cm (measured; docs/kd-control.md says why not 5 cm
// everywhere), and a blow that does not make it step is gone from the tracking within 1 s.
struct HitFigures {
  double deflection = 0;       // [m] max chest distance from the ball-free run, 0.5 s after
  double recovered_error = 0;  // [m] mean body error 1 s after the impact, over the free run's
  bool fell = false;
  bool hit = false;
};

// The thorax's path and the mean body error per step of the Bandai walk at alpha = 0.5, a ball
// launched at the chest at `hit_time` [s] (negative: none), for `duration` [s].
struct WalkRun {
  std::vector<Vec3> chest;
  std::vector<double> error;
  bool fell = false;
};

WalkRun WalkWithBall(double hit_time, double duration, bool hit_response) {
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
  if (hit_time >= 0) {
    launches.push_back({.object = 0,
                        .time = hit_time,
                        .character = 0,
                        .segment = anim::Segment::kThorax,
                        .from = Vec3(1.2, 0, 0.2),
                        .speed = 6.0});
  }
  Simulation sim = Make(std::move(setup), objects, launches);
  WalkRun run;
  while (sim.time() < duration) {
    sim.Step();
    run.chest.push_back(sim.state(0).com_positions_w[thorax]);
    run.error.push_back(sim.metrics(0).tracking_error_mean);
    run.fell = run.fell || sim.metrics(0).fallen;
  }
  return run;
}

// The hit against the free run: what the blow itself did (the chest's deflection over the half
// second after it), and what is left of it a second later (the body error over the free
// walk's own then: a long honest walk drifts from its capture, blow or not).
HitFigures Compare(const WalkRun& free, const WalkRun& hit) {
  HitFigures f;
  f.fell = hit.fell;
  const std::size_t n = std::min(hit.chest.size(), free.chest.size());
  std::size_t impact = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = (hit.chest[i] - free.chest[i]).norm();
    if (impact == 0 && d > 0.005) impact = i;
    if (impact > 0 && i < impact + 500) f.deflection = std::max(f.deflection, d);  // 1 ms steps
  }
  f.hit = impact > 0;
  const std::size_t later = std::min(impact + 1000, n - 1);
  f.recovered_error = hit.error[later] - free.error[later];
  return f;
}

HitFigures BallToTheChest(double hit_time, bool hit_response) {
  return Compare(WalkWithBall(-1, hit_time + 1.5, hit_response),
                 WalkWithBall(hit_time, hit_time + 1.5, hit_response));
}

TEST(SupportRuleTest, BallToTheChestDeflectsAndRecoversAcrossTheGait) {
  const double times[] = {1.0, 1.5, 2.2, 3.0, 4.1, 5.5, 7.0};
  const WalkRun free = WalkWithBall(-1, 8.5, true);
  double sum = 0;
  int recovered = 0;
  for (double t : times) {
    const HitFigures f = Compare(free, WalkWithBall(t, t + 1.5, true));
    const std::string at = std::to_string(t).substr(0, 3);
    RecordProperty("deflection_cm_at_" + at, std::to_string(100 * f.deflection));
    RecordProperty("recovered_error_cm_at_" + at, std::to_string(100 * f.recovered_error));
    ASSERT_TRUE(f.hit) << "the ball never reached the chest at " << t << " s";
    EXPECT_FALSE(f.fell) << t;
    EXPECT_GE(f.deflection, 0.02) << t;
    sum += f.deflection;
    recovered += f.recovered_error < 0.03;
  }
  // measured 3.9-7.0 cm, 4.9 cm on average, and all 7 gone within a second (before the swings
  // cleared the floor, the blows at 2.2 and 5.5 s made it step)
  EXPECT_GE(sum / std::size(times), 0.04);
  EXPECT_GE(recovered, 6);
}

// Without the hit response the trunk's joint trackers, at full strength, hold the chest against
// the ball (measured 1.9 cm at 1.5 s, 7.0 cm with it).
TEST(SupportRuleTest, TheHitResponseGivesWayMore) {
  const HitFigures without = BallToTheChest(1.5, false);
  const HitFigures with = BallToTheChest(1.5, true);
  RecordProperty("deflection_without_cm", std::to_string(100 * without.deflection));
  RecordProperty("deflection_with_cm", std::to_string(100 * with.deflection));
  ASSERT_TRUE(without.hit);
  EXPECT_FALSE(without.fell);
  EXPECT_GT(with.deflection, without.deflection);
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

// Randomised scenes within the documented ranges, each long enough for its ball to reach the
// character (thrown at it from 0.6 m at 5 to 30 m/s) and to answer the blow: no crash, nothing
// non-finite.
TEST(RandomSceneTest, FourHundredScenesStayFinite) {
  const CharacterSetup base = Capture("cmu_07_01_walk");
  std::mt19937 rng(2026);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  int divergences = 0, hits = 0;
  for (int scene = 0; scene < 400; ++scene) {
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
    const double radius = uniform(0.03, 0.3);
    // at the body from 0.6 m plus the ball's radius, in a random direction (below the horizon
    // too: a kick to the shins)
    const int body = static_cast<int>(uniform(0, setup.body.num_bodies() - 1e-9));
    const Vec3 aim = physics::SampleKinematicState(setup.body, setup.motion, setup.start)
                         .bodies_w[body]
                         .translation;
    const Vec3 from = Vec3(uniform(-1, 1), uniform(-1, 1), uniform(-0.5, 1)).normalized();
    const Vec3 start = aim + (0.6 + radius) * from;
    std::vector<physics::ObjectSpec> objects = {
        {.name = "ball",
         .size = Vec3(radius, 0, 0),
         .mass = mass,
         .pose = Transform{Quat::Identity(), Vec3(30, 0, 1)},
         .launches = {{.time = 0.0, .position = start, .velocity = -uniform(5, 30) * from}}}};
    Simulation sim = Make(std::move(setup), objects);
    bool touched = false;
    for (int step = 0; step < 150; ++step) {
      sim.Step();
      for (const SimulationEvent& e : sim.TakeEvents()) {
        divergences += e.kind == EventKind::kDivergence;
        touched =
            touched || (e.kind == EventKind::kContactBegin && e.detail.ends_with("touches ball"));
      }
    }
    hits += touched;
    const CharacterMetrics& m = sim.metrics(0);
    ASSERT_TRUE(std::isfinite(m.tracking_error_mean) && std::isfinite(m.kinetic_energy) &&
                std::isfinite(m.root_height))
        << "scene " << scene;
    const anim::Pose pose = sim.SimulatedPose(0);
    for (const Quat& q : pose.rotations) ASSERT_TRUE(q.coeffs().allFinite()) << "scene " << scene;
    ASSERT_TRUE(sim.world().ObjectPose(0).translation.allFinite()) << "scene " << scene;
  }
  RecordProperty("divergences", std::to_string(divergences));
  RecordProperty("hits", std::to_string(hits));
  EXPECT_GT(hits, 320) << "the balls did not reach the characters";
}

// A blow-up forced (a servo a million times too stiff, undamped): the divergence guard catches it
// in the step it happens, reports it, puts the character back on its target, and the run goes
// on with every figure finite.
TEST(RandomSceneTest, ABlowUpIsCaughtAndReported) {
  CharacterSetup setup = Capture("bandai2_walk_normal");
  setup.kd.k_p = 1e10;
  setup.kd.d_p = 0.0;
  setup.kd.max_force = 1e12;
  setup.kd.fixed_y = 1.0;
  setup.kd.feedforward = false;
  Simulation sim = Make(std::move(setup));
  int divergences = 0;
  std::string detail;
  for (int step = 0; step < 200; ++step) {
    sim.Step();
    for (const SimulationEvent& e : sim.TakeEvents()) {
      if (e.kind != EventKind::kDivergence) continue;
      ++divergences;
      detail = e.detail;
    }
    const CharacterMetrics& m = sim.metrics(0);
    ASSERT_TRUE(std::isfinite(m.tracking_error_mean) && std::isfinite(m.kinetic_energy))
        << "step " << step;
  }
  EXPECT_GE(divergences, 1) << "nothing blew up: the test forces nothing";
  EXPECT_NE(detail.find("back to kinematic playback"), std::string::npos) << detail;
  EXPECT_TRUE(sim.world().kinematic(0));
  EXPECT_LT(sim.metrics(0).tracking_error_max, 0.01) << "back on its target";
}

}  // namespace
}  // namespace tandem::control
