#include "tandem/physics/world.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cstdio>

#include "mocap_data.h"
#include "tandem/anim/kinematics.h"
#include "tandem/io/bvh.h"

namespace tandem::physics {
namespace {

struct Capture {
  anim::Motion motion;
  anim::BodyModel body;
};

Capture LoadCapture(const std::string& name_part) {
  for (const auto& path : tandem::testing::MocapFiles()) {
    if (path.filename().string().find(name_part) == std::string::npos) continue;
    auto clip = io::ReadBvh(path);
    EXPECT_TRUE(clip.ok()) << clip.error().message();
    const auto reference = anim::ForwardKinematics(clip->motion.skeleton, clip->motion.frame(0));
    auto body = anim::BuildBodyModel(clip->motion.skeleton, reference);
    EXPECT_TRUE(body.ok()) << body.error().message();
    return {std::move(clip->motion), std::move(*body)};
  }
  ADD_FAILURE() << "no capture named like " << name_part;
  return {};
}

WorldSpec OneCharacter(const anim::BodyModel& body) {
  WorldSpec spec;
  spec.characters.push_back(CharacterSpec{.name = "actor", .body = body});
  return spec;
}

TEST(WorldTest, BuildsACharacterFromACapture) {
  const Capture cap = LoadCapture("cmu_07_01_walk");
  auto world = World::Create(OneCharacter(cap.body));
  ASSERT_TRUE(world.ok()) << world.error().message();
  EXPECT_EQ(world->num_characters(), 1);
  EXPECT_EQ(world->num_bodies(0), 16);
  EXPECT_NE(world->ModelXml().find("<freejoint name=\"actor/pelvis\"/>"), std::string::npos);
  EXPECT_NE(world->ModelXml().find("type=\"hinge\""), std::string::npos);
}

TEST(WorldTest, StateRoundTripsThroughTheSimulator) {
  const Capture cap = LoadCapture("cmu_07_01_walk");
  auto world = World::Create(OneCharacter(cap.body));
  ASSERT_TRUE(world.ok()) << world.error().message();
  const KinematicState in = SampleKinematicState(cap.body, cap.motion, 1.0);
  world->SetCharacterState(0, in);
  const CharacterState out = world->GetCharacterState(0);
  for (int b = 0; b < world->num_bodies(0); ++b) {
    const auto is_hinge = [&](int i) {
      return i >= 0 && cap.body.bodies[i].kind == anim::BodyJointKind::kHinge;
    };
    const bool hinge = is_hinge(b) || is_hinge(cap.body.bodies[b].parent);
    // hinges drop the off-axis part of a captured knee or elbow rotation (a few degrees), and
    // the hand or foot below inherits it
    const double tolerance = hinge ? 0.3 : 1e-6;
    EXPECT_LT(QuatAngularDistance(in.bodies_w[b].rotation, out.bodies.bodies_w[b].rotation),
              tolerance)
        << cap.body.bodies[b].name;
    if (b == 0) {
      EXPECT_LT((in.bodies_w[b].translation - out.bodies.bodies_w[b].translation).norm(), 1e-9);
      EXPECT_LT((in.linear_velocities_w[b] - out.bodies.linear_velocities_w[b]).norm(), 1e-9);
      EXPECT_LT((in.angular_velocities_w[b] - out.bodies.angular_velocities_w[b]).norm(), 1e-9);
    }
  }
  EXPECT_NEAR(world->GetCharacterState(0).com.z(), 0.95, 0.25);
}

// Handing playback to simulation keeps the motion's momentum (the acceptance bound is 1 %): the
// momentum the capture's bodies carry (the body model's masses times the sampled velocities,
// not read back through the state write) against the simulation's one step after the handover,
// mid-stride on the floor, with gravity and the contacts' impulses of that step accounted.
TEST(WorldTest, HandoverKeepsMomentum) {
  const Capture cap = LoadCapture("cmu_09_01_run");
  WorldSpec spec = OneCharacter(cap.body);
  auto world = World::Create(spec);
  ASSERT_TRUE(world.ok()) << world.error().message();
  // mid-stride of the run, its lowest foot put on the floor
  KinematicState s = SampleKinematicState(cap.body, cap.motion, 0.5);
  double lowest = 1e9;
  for (int b = 0; b < world->num_bodies(0); ++b) {
    lowest = std::min(lowest, anim::LowestPoint(cap.body.bodies[b], s.bodies_w[b]));
  }
  for (Transform& t : s.bodies_w) t.translation.z() -= lowest;
  Vec3 momentum = Vec3::Zero();
  double mass = 0;
  for (int b = 0; b < world->num_bodies(0); ++b) {
    const anim::Body& body = cap.body.bodies[b];
    const Vec3 arm = s.bodies_w[b].rotation * body.com;
    momentum += body.mass * (s.linear_velocities_w[b] + s.angular_velocities_w[b].cross(arm));
    mass += body.mass;
  }
  ASSERT_GT(momentum.norm(), 50.0);  // a running person: ~70 kg at several m/s
  world->SetCharacterState(0, s);
  world->Step();
  Vec3 impulse = mass * spec.gravity * spec.timestep;
  for (const Contact& c : world->Contacts()) {
    if (c.b.kind == ContactSide::Kind::kCharacter) impulse += c.force_w * spec.timestep;
    if (c.a.kind == ContactSide::Kind::kCharacter) impulse -= c.force_w * spec.timestep;
  }
  const CharacterState after = world->GetCharacterState(0);
  std::printf("handover: |p| %.1f N s, off by %.3f N s, step impulse %.3f N s\n", momentum.norm(),
              (after.linear_momentum - momentum - impulse).norm(), impulse.norm());
  EXPECT_LT((after.linear_momentum - momentum - impulse).norm() / momentum.norm(), 0.01);
}

// The kinetic energy of a state, without writing it, is the one the state has once written.
TEST(WorldTest, KineticEnergyOfAStateIsTheWrittenStates) {
  const Capture cap = LoadCapture("cmu_07_01_walk");
  auto world = World::Create(OneCharacter(cap.body));
  ASSERT_TRUE(world.ok());
  world->SetCharacterState(0, SampleKinematicState(cap.body, cap.motion, 1.0));
  const CharacterState written = world->GetCharacterState(0);
  EXPECT_NEAR(world->KineticEnergy(0, written.bodies), written.kinetic_energy,
              1e-9 * written.kinetic_energy);
  EXPECT_GT(written.kinetic_energy, 10.0);
}

// A character floating in zero gravity, posed from the capture and lifted clear of the ground.
struct Floating {
  Capture cap;
  World world;
  KinematicState start;
};

Floating MakeFloating() {
  Capture cap = LoadCapture("cmu_07_01_walk");
  WorldSpec spec = OneCharacter(cap.body);
  spec.gravity = Vec3::Zero();
  spec.characters[0].joint_damping = 0;
  auto world = World::Create(spec);
  EXPECT_TRUE(world.ok()) << world.error().message();
  KinematicState start = SampleKinematicState(cap.body, cap.motion, 0.5);
  for (Transform& t : start.bodies_w) t.translation.z() += 3.0;
  for (Vec3& v : start.angular_velocities_w) v.setZero();
  for (Vec3& v : start.linear_velocities_w) v = Vec3(0.3, -0.2, 0.1);
  world->SetCharacterState(0, start);
  return {std::move(cap), std::move(*world), std::move(start)};
}

// The state read after Step is the integrated one (mj_step1 runs at the end of the step).
TEST(WorldTest, StateAfterStepIsTheIntegratedState) {
  Floating f = MakeFloating();
  const CharacterState before = f.world.GetCharacterState(0);
  for (int i = 0; i < 10; ++i) f.world.Step();
  const CharacterState after = f.world.GetCharacterState(0);
  // free flight at constant momentum: the centre of mass moved by v * 10 dt exactly
  const Vec3 v = before.linear_momentum / f.cap.body.total_mass;
  EXPECT_LT((after.com - before.com - v * 10 * f.world.spec().timestep).norm(), 1e-9);
}

// Body forces act at the centre of mass and torques on the body: over one step the whole
// character's linear momentum changes by F dt and its angular momentum about the centre of mass
// by ((x_b - com) x F + tau) dt.
TEST(WorldTest, BodyLoadsChangeMomentumAsNewtonSays) {
  Floating f = MakeFloating();
  const double dt = f.world.spec().timestep;
  const CharacterState before = f.world.GetCharacterState(0);
  const Vec3 force(40, -25, 60), torque(3, 5, -2);
  const int hand = f.cap.body.segment_to_body[static_cast<int>(anim::Segment::kHandLeft)];
  const int thigh = f.cap.body.segment_to_body[static_cast<int>(anim::Segment::kThighRight)];
  f.world.ApplyBodyForce(0, hand, force);
  f.world.ApplyBodyTorque(0, thigh, torque);
  f.world.Step();
  const CharacterState after = f.world.GetCharacterState(0);
  const Vec3 dp = after.linear_momentum - before.linear_momentum;
  EXPECT_LT((dp - force * dt).norm(), 1e-6 * force.norm()) << dp.transpose();
  const Vec3 expected = ((before.com_positions_w[hand] - before.com).cross(force) + torque) * dt;
  const Vec3 dl = after.angular_momentum - before.angular_momentum;
  // first order in dt: the bodies move during the step
  EXPECT_LT((dl - expected).norm(), 0.02 * expected.norm())
      << dl.transpose() << " vs " << expected.transpose();
  // loads last one step
  const CharacterState later = (f.world.Step(), f.world.GetCharacterState(0));
  EXPECT_LT((later.linear_momentum - after.linear_momentum).norm(), 1e-6);
}

// The joint-space dynamics the world reports predict what a step does: with the body in free
// flight and no other load, a joint torque tau changes the joint velocities by dt M^-1 tau.
TEST(WorldTest, JointDynamicsPredictTheStep) {
  Floating f = MakeFloating();
  const anim::BodyModel& body = f.cap.body;
  Eigen::MatrixXd mass;
  Eigen::VectorXd bias;
  f.world.GetJointDynamics(0, mass, bias);
  ASSERT_EQ(mass.rows(), mass.cols());
  EXPECT_LT((mass - mass.transpose()).norm(), 1e-12);
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(mass).info(), Eigen::Success);
  EXPECT_LT(bias.norm(), 1e-9);  // no gravity, no spin, no damping

  const int elbow = body.segment_to_body[static_cast<int>(anim::Segment::kForearmLeft)];
  const int hip = body.segment_to_body[static_cast<int>(anim::Segment::kThighRight)];
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(mass.rows());
  tau[f.world.JointDofIndex(0, elbow)] = 2.0;
  tau.segment<3>(f.world.JointDofIndex(0, hip)) = Vec3(5, -3, 1);
  const auto joint_velocities = [&] {
    const JointState js = f.world.GetJointState(0);
    Eigen::VectorXd v = Eigen::VectorXd::Zero(mass.rows());
    for (int b = 1; b < body.num_bodies(); ++b) {
      const int i = f.world.JointDofIndex(0, b);
      if (body.bodies[b].kind == anim::BodyJointKind::kHinge) {
        v[i] = js.velocities[b].dot(body.bodies[b].hinge_axis);
      } else {
        v.segment<3>(i) = js.velocities[b];
      }
    }
    return v;
  };
  const Eigen::VectorXd before = joint_velocities();
  f.world.ApplyJointTorque(0, elbow, 2.0 * body.bodies[elbow].hinge_axis);
  f.world.ApplyJointTorque(0, hip, Vec3(5, -3, 1));
  f.world.Step();
  const Eigen::VectorXd predicted = f.world.spec().timestep * mass.ldlt().solve(tau);
  const Eigen::VectorXd dv = (joint_velocities() - before).tail(mass.rows() - 6);
  EXPECT_LT((dv - predicted.tail(mass.rows() - 6)).norm(), 1e-6 * predicted.norm())
      << dv.transpose() << "\n"
      << predicted.tail(mass.rows() - 6).transpose();
}

// The per-frame track equals the capture's frames at frame times and moves smoothly between.
TEST(KinematicTrackTest, MatchesTheFramesAndInterpolatesBetween) {
  const Capture cap = LoadCapture("bandai2_walk_normal");
  KinematicTrack track;
  KinematicState out;
  const double dt = 1.0 / cap.motion.frame_rate;
  for (int f = 10; f < 20; ++f) {
    track.Sample(cap.body, cap.motion, f * dt, out);
    const KinematicState exact = SampleKinematicState(cap.body, cap.motion, f * dt);
    for (int b = 0; b < cap.body.num_bodies(); ++b) {
      EXPECT_LT((out.bodies_w[b].translation - exact.bodies_w[b].translation).norm(), 1e-9);
      EXPECT_LT(QuatAngularDistance(out.bodies_w[b].rotation, exact.bodies_w[b].rotation), 1e-9);
    }
    // half way: within what a frame moves, and the velocity integrates to the frame step
    track.Sample(cap.body, cap.motion, (f + 0.5) * dt, out);
    const KinematicState a = SampleKinematicState(cap.body, cap.motion, f * dt);
    const KinematicState b = SampleKinematicState(cap.body, cap.motion, (f + 1) * dt);
    for (int k = 0; k < cap.body.num_bodies(); ++k) {
      const Vec3 mid = 0.5 * (a.bodies_w[k].translation + b.bodies_w[k].translation);
      EXPECT_LT((out.bodies_w[k].translation - mid).norm(), 1e-9);
      const Vec3 step = b.bodies_w[k].translation - a.bodies_w[k].translation;
      EXPECT_LT((out.linear_velocities_w[k] * dt - step).norm(), 0.5 * step.norm() + 2e-3);
    }
  }
  // clamped past the end, and a jump backwards recomputes
  track.Sample(cap.body, cap.motion, cap.motion.duration() + 1, out);
  EXPECT_EQ(out.bodies_w.size(), cap.body.bodies.size());
  track.Sample(cap.body, cap.motion, 0.0, out);
  const KinematicState first = SampleKinematicState(cap.body, cap.motion, 0.0);
  EXPECT_LT((out.bodies_w[0].translation - first.bodies_w[0].translation).norm(), 1e-9);
}

TEST(WorldTest, BallRestsOnGroundWithItsWeight) {
  WorldSpec spec;
  spec.objects.push_back(ObjectSpec{.name = "ball",
                                    .shape = Shape::kSphere,
                                    .size = Vec3(0.1, 0, 0),
                                    .mass = 2.0,
                                    .pose = Transform{Quat::Identity(), Vec3(0, 0, 0.1)}});
  auto world = World::Create(spec);
  ASSERT_TRUE(world.ok()) << world.error().message();
  for (int i = 0; i < 500; ++i) world->Step();
  const auto contacts = world->Contacts();
  Vec3 total = Vec3::Zero();
  for (const Contact& c : contacts) {
    if (c.b.kind == ContactSide::Kind::kObject) total += c.force_w;
    if (c.a.kind == ContactSide::Kind::kObject) total -= c.force_w;
  }
  ASSERT_FALSE(contacts.empty());
  EXPECT_NEAR(total.z(), 2.0 * 9.81, 0.5);
  EXPECT_NEAR(world->ObjectPose(0).translation.z(), 0.1, 0.01);
}

TEST(WorldTest, KinematicCharacterPushesButIsNotPushed) {
  const Capture cap = LoadCapture("cmu_07_01_walk");
  WorldSpec spec = OneCharacter(cap.body);
  const KinematicState s = SampleKinematicState(cap.body, cap.motion, 0.0);
  const Vec3 chest = s.bodies_w[cap.body.segment_to_body[2]].translation;
  spec.objects.push_back(ObjectSpec{
      .name = "ball",
      .shape = Shape::kSphere,
      .size = Vec3(0.1, 0, 0),
      .mass = 1.0,
      .launches = {
          Launch{.time = 0.0, .position = chest + Vec3(1.0, 0, 0.1), .velocity = Vec3(-6, 0, 0)}}});
  auto world = World::Create(spec);
  ASSERT_TRUE(world.ok()) << world.error().message();
  world->SetKinematic(0, true);
  world->SetKinematicTarget(0, s);
  world->SetCharacterState(0, s);
  for (int i = 0; i < 400; ++i) world->Step();
  // the ball bounced back; the character did not move
  EXPECT_GT(world->ObjectVelocity(0).x(), 0.5);
  const CharacterState after = world->GetCharacterState(0);
  EXPECT_LT((after.bodies.bodies_w[0].translation - s.bodies_w[0].translation).norm(), 1e-3);
  const auto events = world->TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, WorldEvent::Kind::kLaunch);
}

TEST(WorldTest, DivergenceFallsBackToKinematicPlayback) {
  const Capture cap = LoadCapture("cmu_07_01_walk");
  auto world = World::Create(OneCharacter(cap.body));
  ASSERT_TRUE(world.ok()) << world.error().message();
  const KinematicState s = SampleKinematicState(cap.body, cap.motion, 0.0);
  world->SetKinematicTarget(0, s);
  world->SetCharacterState(0, s);
  world->ApplyBodyForce(0, 5, Vec3(std::nan(""), 0, 0));
  world->Step();
  const auto events = world->TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, WorldEvent::Kind::kDivergence);
  EXPECT_TRUE(world->kinematic(0));
  world->Step();  // keeps going
  const CharacterState after = world->GetCharacterState(0);
  EXPECT_TRUE(after.com.allFinite());
  EXPECT_LT((after.bodies.bodies_w[0].translation - s.bodies_w[0].translation).norm(), 0.01);

  // an absurd force makes speeds explode: caught the same way
  world->SetKinematic(0, false);
  world->ApplyBodyForce(0, 5, Vec3(1e9, 0, 0));
  world->Step();
  EXPECT_EQ(world->TakeEvents().size(), 1u);
  EXPECT_TRUE(world->kinematic(0));
}

TEST(WorldTest, RejectsBadSpecsWithTheField) {
  WorldSpec spec;
  spec.timestep = 0;
  auto w = World::Create(spec);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().where, "timestep");
  spec.timestep = 0.001;
  spec.objects.push_back(ObjectSpec{.name = "a b"});
  w = World::Create(spec);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().where, "objects[0]");
  spec.objects[0] = ObjectSpec{.name = "box", .shape = Shape::kBox, .size = Vec3(0.1, 0.1, 0)};
  w = World::Create(spec);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().why.find("positive"), std::string::npos);
}

}  // namespace
}  // namespace tandem::physics

namespace tandem::physics {
namespace {

// Buffers stay bounded: 32 characters build and step (a per-body constraint allowance once made
// 16 need over 2 GB).
TEST(WorldTest, ThirtyTwoCharactersBuildAndStep) {
  const Capture cap = LoadCapture("cmu_07_01_walk");
  WorldSpec spec;
  const KinematicState s = SampleKinematicState(cap.body, cap.motion, 0.5);
  for (int i = 0; i < 32; ++i) {
    // not "c" + ...: GCC 12's -Wrestrict misfires on it (PR 105329)
    spec.characters.push_back(
        CharacterSpec{.name = std::string("c").append(std::to_string(i)), .body = cap.body});
  }
  auto world = World::Create(spec);
  ASSERT_TRUE(world.ok()) << world.error().message();
  for (int i = 0; i < 32; ++i) {
    KinematicState placed = s;
    for (Transform& t : placed.bodies_w) t.translation += Vec3(2.0 * (i % 8), 2.0 * (i / 8), 0);
    world->SetCharacterState(i, placed);
  }
  for (int step = 0; step < 5; ++step) world->Step();
  for (const WorldEvent& e : world->TakeEvents()) ADD_FAILURE() << e.detail;
  EXPECT_TRUE(world->GetCharacterState(31).com.allFinite());
}

}  // namespace
}  // namespace tandem::physics

namespace tandem::physics {
namespace {

// A limp character held by one hand hangs from the grip: the hand stays where it took hold
// while the body swings below it, and falls once it lets go.
TEST(WorldTest, GripCarriesTheBodyAndLetsGo) {
  const Capture cap = LoadCapture("cmu_07_01_walk");
  const int hand = cap.body.segment_to_body[static_cast<int>(anim::Segment::kHandLeft)];
  ASSERT_GE(hand, 0);
  WorldSpec spec = OneCharacter(cap.body);
  // lift the standing pose 2 m and hold the left hand where it is then: hanging from a hand at
  // hip height plus 2 m, with the arm up, the feet stay clear of the ground
  KinematicState s = SampleKinematicState(cap.body, cap.motion, 0.5);
  for (Transform& t : s.bodies_w) t.translation.z() += 2.0;
  for (Vec3& v : s.linear_velocities_w) v.setZero();
  for (Vec3& w : s.angular_velocities_w) w.setZero();
  const Vec3 grip_w = s.bodies_w[hand].translation;
  spec.grips.push_back(GripSpec{.character = 0, .body = hand, .target_w = grip_w});
  auto world = World::Create(spec);
  ASSERT_TRUE(world.ok()) << world.error().message();
  EXPECT_NE(world->ModelXml().find("<connect name=\"grip/0\""), std::string::npos);
  world->SetCharacterState(0, s);
  double worst = 0, sum = 0;
  for (int i = 0; i < 2000; ++i) {
    world->Step();
    worst = std::max(worst, world->GripError(0));
    sum += world->GripError(0);
  }
  // 70 kg swinging on one hand through a constraint with a 5 ms time constant: millimetres,
  // a centimetre or so at the bottom of the first drop
  std::printf("grip error: mean %.2f mm, worst %.2f mm\n", sum / 2000 * 1e3, worst * 1e3);
  EXPECT_LT(worst, 0.02) << "the hand slipped from the grip";
  EXPECT_LT(sum / 2000, 0.005);
  const CharacterState held = world->GetCharacterState(0);
  // the body turned to hang under the hand: the centre of mass below the grip by about an arm
  // and half a trunk, and nearly under it
  const Vec3 below = grip_w - held.com;
  EXPECT_GT(below.z(), 0.5);
  EXPECT_LT(below.z(), 1.2);
  EXPECT_LT(below.head<2>().norm(), 0.8) << "farther out than the body is long";
  EXPECT_GT(held.bodies.bodies_w[0].translation.z(), 1.0) << "the body is down on the floor";
  // what the bar carries: the body's weight, over a second of its swing
  Vec3 carried = Vec3::Zero();
  for (int i = 0; i < 1000; ++i) {
    world->Step();
    carried += world->GripForce(0) / 1000.0;
  }
  double mass = 0;
  for (const anim::Body& b : cap.body.bodies) mass += b.mass;
  EXPECT_NEAR(carried.z(), mass * 9.81, 0.1 * mass * 9.81);

  world->SetGrip(0, false);
  EXPECT_FALSE(world->grip_active(0));
  for (int i = 0; i < 500; ++i) world->Step();
  EXPECT_GT(world->GripError(0), 0.5) << "let go, the body falls away from the bar";
  // and it takes hold again at a new point
  const Vec3 there = world->GripPoint(0);
  world->SetGrip(0, true, there);
  EXPECT_TRUE(world->grip_active(0));
  for (int i = 0; i < 100; ++i) world->Step();
  EXPECT_LT(world->GripError(0), 0.05);
}

TEST(WorldTest, RejectsBadGrips) {
  const Capture cap = LoadCapture("cmu_07_01_walk");
  WorldSpec spec = OneCharacter(cap.body);
  spec.grips.push_back(GripSpec{.character = 1, .body = 0});
  auto w = World::Create(spec);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().where, "grips[0]");
  spec.grips[0] = GripSpec{.character = 0, .body = 99};
  EXPECT_FALSE(World::Create(spec).ok());
  spec.grips[0] = GripSpec{.character = 0, .body = 0, .time_constant = 0.001};
  w = World::Create(spec);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().why.find("two timesteps"), std::string::npos);
}

}  // namespace
}  // namespace tandem::physics
