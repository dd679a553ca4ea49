// An LS character composed in the simulation loop (control/ls_stream.h): the character's
// constraint states include what the simulated body touches. The scene is examples/
// hang_letgo.toml's, built by hand: Tandem's walker (examples/walk_wave.bvh) drives a KD
// character hanging by its left hand from a grip at 2.24 m (the example examples/hang_swing.bvh,
// on the same joints), whose grip ends at 0.5 s.
#include "tandem/control/ls_stream.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "mocap_data.h"
#include "tandem/anim/sampling.h"
#include "tandem/io/bvh.h"

namespace tandem::control {
namespace {

using anim::Segment;

constexpr double kLetGo = 0.5;  // [s]
const Vec3 kBar(0, 0, 2.24);    // [m]

struct LetGoScene {
  SimulationSpec spec;
  anim::Motion performer;  // the character's motion before composition
};

LetGoScene MakeLetGoScene() {
  LetGoScene scene;
  auto walk = io::ReadBvh(testing::SourceDir() / "examples" / "walk_wave.bvh");
  auto example = io::ReadBvh(testing::SourceDir() / "examples" / "hang_swing.bvh");
  EXPECT_TRUE(walk && example);
  if (!walk || !example) return scene;
  auto setup = PrepareCharacter("hanger", walk->motion);
  EXPECT_TRUE(setup) << setup.error().message();
  if (!setup) return scene;
  setup->controller = ControllerKind::kKd;
  setup->kd.support.airborne = AirborneRule::kPureDynamic;  // a ballistic drop, as the scene
  LsPolicySpec ls{.body = setup->body,
                  .skeleton = setup->motion.skeleton,
                  .reference = setup->motion.frame(0),
                  .example = example->motion};
  ls.example.skeleton = ls.skeleton;
  ls.performer_constrained = std::vector<std::uint8_t>{0, 0, 0, 1, 1};  // the walker's feet
  ls.constraints.push_back(
      {.effector = Segment::kHandLeft, .start = 0, .end = ls.example.duration(), .target_w = kBar});
  setup->ls = std::move(ls);
  const int hand = setup->body.segment_to_body[static_cast<int>(Segment::kHandLeft)];
  setup->grips.push_back({.body = hand, .target_w = kBar, .end = kLetGo});
  scene.performer = setup->motion;
  auto policy = CreateLsPolicy(*setup);
  EXPECT_TRUE(policy) << policy.error().message();
  if (policy) setup->motion = ApplyLsPolicy(*policy, setup->motion);
  scene.spec.characters.push_back(std::move(*setup));
  return scene;
}

bool SameBodies(const physics::CharacterState& a, const physics::CharacterState& b) {
  for (std::size_t i = 0; i < a.bodies.bodies_w.size(); ++i) {
    const Transform &p = a.bodies.bodies_w[i], &q = b.bodies.bodies_w[i];
    if (p.translation != q.translation || p.rotation.coeffs() != q.rotation.coeffs()) return false;
  }
  return true;
}

// Until the character touches anything, composing in the loop is composing beforehand: the
// frames, and so the simulation, are the same bit for bit.
TEST(LsStreamTest, UntouchedItIsTheMotionComposedBeforehand) {
  LetGoScene scene = MakeLetGoScene();
  ASSERT_EQ(scene.spec.characters.size(), 1u);
  auto before = Simulation::Create(scene.spec);
  auto streamed = Simulation::Create(scene.spec);
  ASSERT_TRUE(before && streamed);
  auto stream = LsStream::Create(*streamed, 0, scene.performer);
  ASSERT_TRUE(stream) << stream.error().message();
  const anim::Motion& composed = scene.spec.characters[0].motion;
  const double dt = streamed->spec().timestep;
  while (streamed->time() < kLetGo - 0.05) {
    stream->ComposeAhead(*streamed, streamed->time() + dt);
    before->Step();
    streamed->Step();
    ASSERT_TRUE(SameBodies(before->state(0), streamed->state(0))) << streamed->time();
  }
  const anim::Motion& recomposed = streamed->spec().characters[0].motion;
  ASSERT_GT(stream->frames().size(), 10u);
  for (std::size_t f = 0; f < stream->frames().size(); ++f) {
    const anim::Pose a = composed.frame(static_cast<int>(f)),
                     b = recomposed.frame(static_cast<int>(f));
    for (int j = 0; j < a.num_joints(); ++j) {
      ASSERT_EQ(a.rotations[j].coeffs(), b.rotations[j].coeffs()) << f << " " << j;
      ASSERT_EQ(a.translations[j], b.translations[j]) << f << " " << j;
    }
  }
  // nothing was touched
  for (const LsFrame& lf : stream->frames()) {
    EXPECT_EQ(std::count(lf.touching.begin(), lf.touching.end(), 1), 0);
  }
}

// After letting go the body lands on its feet, which the walker has planted too: constrained for
// both, so x on the legs goes to 0 (the halflife's pace) and the legs follow the performer
// instead of the hanging example; the frames composed beforehand keep x = 1 on them.
TEST(LsStreamTest, LandedFeetAreConstrainedForTheCharacter) {
  LetGoScene scene = MakeLetGoScene();
  ASSERT_EQ(scene.spec.characters.size(), 1u);
  auto sim = Simulation::Create(scene.spec);
  ASSERT_TRUE(sim);
  auto stream = LsStream::Create(*sim, 0, scene.performer);
  ASSERT_TRUE(stream) << stream.error().message();
  const anim::BodyModel& body = sim->spec().characters[0].body;
  const int foot = body.segment_to_body[static_cast<int>(Segment::kFootLeft)];
  const int knee = body.body(Segment::kShankLeft).joint;
  const double dt = sim->spec().timestep, rate = scene.performer.frame_rate;
  double landed = -1;  // [s]
  while (sim->time() < 2.0) {
    stream->ComposeAhead(*sim, sim->time() + dt);
    sim->Step();
    if (landed < 0 && sim->time() > kLetGo && sim->touching_support(0, foot)) landed = sim->time();
  }
  RecordProperty("landed_s", std::to_string(landed));
  ASSERT_GT(landed, kLetGo) << "the feet never touched the floor";
  ASSERT_LT(landed, 1.2);
  const auto frames = stream->frames();
  const int frame_landed = static_cast<int>(landed * rate);
  ASSERT_GT(static_cast<int>(frames.size()), frame_landed + static_cast<int>(0.3 * rate));
  for (int f = 0; f < frame_landed - 2; ++f) {
    EXPECT_EQ(frames[f].x[knee], 1.0) << "before landing, the example's: frame " << f;
    EXPECT_EQ(frames[f].root_example, 1.0) << f;
  }
  // within 0.3 s of landing (touch_halflife, and the two frames composed ahead)
  double lowest = 1, lowest_root = 1;
  for (int f = frame_landed; f <= frame_landed + static_cast<int>(0.3 * rate); ++f) {
    lowest = std::min(lowest, frames[f].x[knee]);
    lowest_root = std::min(lowest_root, frames[f].root_example);
  }
  RecordProperty("knee_x_min_after_landing", std::to_string(lowest));
  EXPECT_LT(lowest, 0.05);
  EXPECT_LT(lowest_root, 0.05);
  // on its feet: the walker's legs under the body, not the hanging example's
  EXPECT_GT(sim->metrics(0).root_height, 0.7);
  EXPECT_FALSE(sim->metrics(0).has_fallen);
}

TEST(LsStreamTest, BadInputIsRefusedNamingTheCharacter) {
  LetGoScene scene = MakeLetGoScene();
  ASSERT_EQ(scene.spec.characters.size(), 1u);
  auto sim = Simulation::Create(scene.spec);
  ASSERT_TRUE(sim);
  anim::Motion short_performer = anim::ExtractRange(scene.performer, 0, 0.5);
  auto bad = LsStream::Create(*sim, 0, short_performer);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().where, "hanger") << bad.error().message();
  bad = LsStream::Create(*sim, 0, scene.performer, {0.0, 1.0});
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().where, "hanger") << bad.error().message();
  EXPECT_FALSE(LsStream::Create(*sim, 1, scene.performer));
}

}  // namespace
}  // namespace tandem::control
