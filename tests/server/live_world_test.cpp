// The live world: performer frames become the target, a dropout holds the last pose, commands
// reach the simulation.
#include "tandem/server/live_world.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>

#include "error_spread.h"
#include "mocap_data.h"
#include "tandem/anim/sampling.h"
#include "tandem/io/bvh.h"
#include "tandem/io/scene.h"
#include "tandem/recognition/example_clock.h"
#include "tandem/recognition/features.h"
#include "tandem/runtime/scene_setup.h"
#include "test_scene.h"

namespace tandem::server {
namespace {

PoseFrame FrameOf(const anim::Motion& clip, int f, std::uint32_t seq) {
  PoseFrame frame{.seq = seq, .root = clip.translation_frames()(f, 0)};
  for (int j = 0; j < clip.num_joints(); ++j)
    frame.rotations.push_back(clip.rotation_frames()(f, j));
  return frame;
}

// An LS policy for a live walker hanging from a bar, built by hand as apps/scene_setup.cpp builds
// examples/hang.toml's: the example is examples/hang_swing.bvh (the same joints; the character's
// bone offsets), the left hand held on `bar` over the whole example (unset: where the example's
// own hand is), the performer's feet planted.
control::LsPolicySpec HangingFrom(const control::CharacterSetup& setup,
                                  std::optional<Vec3> bar = std::nullopt) {
  auto example = io::ReadBvh(testing::SourceDir() / "examples" / "hang_swing.bvh");
  EXPECT_TRUE(example) << example.error().message();
  control::LsPolicySpec ls;
  ls.body = setup.body;
  ls.skeleton = setup.motion.skeleton;
  ls.reference = setup.motion.frame(0);
  if (!example) return ls;
  ls.example = example->motion;
  ls.example.skeleton = ls.skeleton;
  ls.performer_constrained = std::vector<std::uint8_t>{0, 0, 0, 1, 1};
  ls.constraints.push_back({.effector = anim::Segment::kHandLeft,
                            .start = 0,
                            .end = ls.example.duration(),
                            .target_w = bar});
  return ls;
}

TEST(LiveWorld, LiveFramesBecomeTheTargetAndDropoutHolds) {
  auto live = LiveWorld::Create(testing::WalkSpec(1));
  ASSERT_TRUE(live) << live.error().message();
  const anim::Motion& clip = testing::WalkClip();
  // the clip's own frames from where the scene motion starts, at the clip's rate
  const int first = anim::LeadingPoseFrames(clip);
  const double step = 1.0 / clip.frame_rate;
  for (int f = 0; f < 30; ++f) {
    live->SetLivePose(0, FrameOf(clip, first + f, f), clip.frame_rate);
    for (int s = 0; s < static_cast<int>(step / live->spec().timestep); ++s) live->Step();
  }
  EXPECT_TRUE(live->live(0));
  EXPECT_EQ(live->live_seq(0), 29);
  const auto state = nlohmann::json::parse(live->StateJson(1, false, 1));
  const auto& ch = state["characters"][0];
  EXPECT_TRUE(ch["live"].get<bool>());
  EXPECT_EQ(ch["performer_seq"].get<int>(), 29);
  // the simulated body follows the live target
  EXPECT_LT(live->tracking_error(0), 0.1);
  const double target_x = ch["target"][0].get<double>();
  live->ReleaseLive(0);
  EXPECT_FALSE(live->live(0));
  for (int s = 0; s < 50; ++s) live->Step();
  const auto held = nlohmann::json::parse(live->StateJson(1, false, 2));
  EXPECT_NEAR(held["characters"][0]["target"][0].get<double>(), target_x, 1e-3);
  EXPECT_NE(held["events"].dump().find("holding the last pose"), std::string::npos);
}

TEST(LiveWorld, PlacementMovesLiveFrames) {
  const Transform shift{Quat::Identity(), Vec3(5, 0, 0)};
  auto placed = LiveWorld::Create(testing::WalkSpec(1), {shift});
  ASSERT_TRUE(placed);
  const anim::Motion& clip = testing::WalkClip();
  placed->SetLivePose(0, FrameOf(clip, 40, 1), clip.frame_rate);
  placed->Step();
  const auto state = nlohmann::json::parse(placed->StateJson(1, false, 1));
  // the pelvis body's frame is the root joint's here
  EXPECT_NEAR(state["characters"][0]["target"][0].get<double>(),
              clip.translation_frames()(40, 0).x() + 5, 0.05);
  EXPECT_FALSE(LiveWorld::Create(testing::WalkSpec(1), {shift, shift}));
}

TEST(LiveWorld, ThrowLaunchesAProjectileAtTheBody) {
  auto live = LiveWorld::Create(testing::WalkSpec(1));
  ASSERT_TRUE(live);
  const int ball = static_cast<int>(live->spec().objects.size()) - kProjectiles;
  const Vec3 parked = live->world().ObjectPose(ball).translation;
  ASSERT_TRUE(live->Apply(ThrowCommand{.character = "actor", .body = "thorax"}));
  live->Step();
  const Vec3 flying = live->world().ObjectPose(ball).translation;
  EXPECT_GT((flying - parked).norm(), 50);  // brought in from 100 m out
  EXPECT_LT(flying.norm(), 5);
  const std::string state = live->StateJson(1, false, 1);
  EXPECT_NE(state.find("\"kind\":\"throw\""), std::string::npos);
}

TEST(LiveWorld, UnknownNamesAreRefused) {
  auto live = LiveWorld::Create(testing::WalkSpec(1));
  ASSERT_TRUE(live);
  auto who = live->Apply(PushCommand{.character = "nobody"});
  ASSERT_FALSE(who);
  EXPECT_EQ(who.error().where, "character");
  auto body = live->Apply(PushCommand{.character = "actor", .body = "tail"});
  ASSERT_FALSE(body);
  EXPECT_EQ(body.error().where, "body");
}

TEST(LiveWorld, PushMovesTheBodyAndResetRestarts) {
  auto pushed = LiveWorld::Create(testing::WalkSpec(1));
  auto still = LiveWorld::Create(testing::WalkSpec(1));
  ASSERT_TRUE(pushed && still);
  ASSERT_TRUE(pushed->Apply(SetCommand{.character = "actor", .y = std::optional<double>(0.0)}));
  ASSERT_TRUE(still->Apply(SetCommand{.character = "actor", .y = std::optional<double>(0.0)}));
  ASSERT_TRUE(pushed->Apply(PushCommand{
      .character = "actor", .body = "thorax", .force = Vec3(0, 600, 0), .duration = 0.1}));
  for (int s = 0; s < 200; ++s) {
    pushed->Step();
    still->Step();
  }
  const double dy =
      pushed->world().GetCharacterState(0).com.y() - still->world().GetCharacterState(0).com.y();
  EXPECT_GT(dy, 0.02);
  ASSERT_TRUE(pushed->Apply(ResetCommand{}));
  EXPECT_EQ(pushed->time(), 0);
}

TEST(LiveWorld, SceneJsonDescribesBodies) {
  auto live = LiveWorld::Create(testing::WalkSpec(2));
  ASSERT_TRUE(live);
  const auto scene = nlohmann::json::parse(live->SceneJson());
  ASSERT_EQ(scene["characters"].size(), 2u);
  EXPECT_EQ(scene["characters"][1]["name"], "other");
  EXPECT_EQ(scene["characters"][0]["bodies"].size(), live->spec().characters[0].body.bodies.size());
  EXPECT_EQ(scene["objects"].size(), static_cast<std::size_t>(kProjectiles));
}

// Issue 5: the scene file's LS policy drives a live performer. The project's walking clip
// streams as the performer; the example is the project's hanging swing (examples/hang_swing.bvh,
// the same skeleton) with the left hand on its own bar grip. The target's left hand is where the
// example's grip is, though the walker's hand swings at its hip.
TEST(LiveWorld, LsPolicyComposesAndRepairsEveryPerformerFrame) {
  control::SimulationSpec spec = testing::WalkSpec(1);
  control::CharacterSetup& setup = spec.characters[0];
  setup.ls = HangingFrom(setup);
  setup.controller = control::ControllerKind::kKinematic;
  auto live = LiveWorld::Create(std::move(spec));
  ASSERT_TRUE(live) << live.error().message();
  EXPECT_EQ(live->ls_frame(0), nullptr);
  const anim::Motion& clip = testing::WalkClip();
  const int first = anim::LeadingPoseFrames(clip);
  const double step = 1.0 / clip.frame_rate;
  const int hand =
      live->spec().characters[0].body.segment_to_body[static_cast<int>(anim::Segment::kHandLeft)];
  double worst = 0, before = 0;
  for (int f = 0; f < 30; ++f) {
    live->SetLivePose(0, FrameOf(clip, first + f, f), clip.frame_rate);
    const control::LsFrame* lf = live->ls_frame(0);
    ASSERT_NE(lf, nullptr);
    ASSERT_EQ(lf->targets.size(), 1u);
    before = std::max(before, lf->error_before);
    for (int s = 0; s < static_cast<int>(step / live->spec().timestep); ++s) live->Step();
    // the kinematic character's hand body is on the repaired grip
    const Vec3 at = live->simulation().target(0).bodies_w[hand].translation;
    worst = std::max(worst, (at - lf->targets[0].position_w).norm());
  }
  EXPECT_GT(before, 0.3);  // the walker's hand is far from the grip
  EXPECT_LT(worst, 0.01);
}

// A live walker drives a KD character hanging from a grip (examples/hang_physical.toml's setup,
// built by hand): the policy repairs every performer frame onto the bar and the grip, not the
// hand's servo, carries the body, so it hangs below the bar the whole time.
TEST(LiveWorld, LivePerformerDrivesACharacterHangingFromAGrip) {
  control::SimulationSpec spec = testing::WalkSpec(1);
  control::CharacterSetup& setup = spec.characters[0];
  const Vec3 bar(0, 0, 2.24);
  control::LsPolicySpec ls = HangingFrom(setup, bar);
  // the scene's motion (and so the start state) is the composed and repaired walk, as
  // apps/scene_setup.cpp makes it: the character starts hanging
  auto policy = control::LsPolicy::Create(ls);
  ASSERT_TRUE(policy) << policy.error().message();
  setup.motion = control::ApplyLsPolicy(*policy, setup.motion);
  setup.ls = std::move(ls);
  setup.controller = control::ControllerKind::kKd;
  const int hand = setup.body.segment_to_body[static_cast<int>(anim::Segment::kHandLeft)];
  setup.grips.push_back({.body = hand, .target_w = bar});
  auto live = LiveWorld::Create(std::move(spec));
  ASSERT_TRUE(live) << live.error().message();
  const anim::Motion& clip = testing::WalkClip();
  const int first = anim::LeadingPoseFrames(clip);
  const double step = 1.0 / clip.frame_rate;
  double worst = 0, lowest = 1e9;
  for (int f = 0; f < 45; ++f) {
    live->SetLivePose(0, FrameOf(clip, first + f, f), clip.frame_rate);
    for (int s = 0; s < static_cast<int>(step / live->spec().timestep); ++s) {
      live->Step();
      const control::CharacterMetrics& m = live->simulation().metrics(0);
      ASSERT_EQ(m.grip_errors.size(), 1u);
      worst = std::max(worst, m.grip_errors[0]);
      lowest = std::min(lowest, m.root_height);
    }
  }
  EXPECT_LT(worst, 0.01) << "the wrist left the bar";
  EXPECT_GT(lowest, 1.0) << "the body is not hanging";
  EXPECT_FALSE(live->simulation().metrics(0).has_fallen);
}

// examples/hang_letgo.toml's setup, built by hand: a KD walker hanging from `bar` by its left
// hand until `let_go` [s] (the grip and, through CreateLsPolicy, the policy's constraint).
control::SimulationSpec LettingGo(const Vec3& bar, double let_go) {
  control::SimulationSpec spec = testing::WalkSpec(1);
  control::CharacterSetup& setup = spec.characters[0];
  setup.ls = HangingFrom(setup, bar);
  setup.controller = control::ControllerKind::kKd;
  const int hand = setup.body.segment_to_body[static_cast<int>(anim::Segment::kHandLeft)];
  setup.grips.push_back({.body = hand, .target_w = bar, .end = let_go});
  return spec;
}

// Letting go live (LettingGo): the grip ends at 0.5 s, and with it the policy's constraint on
// the same hand (control::CreateLsPolicy couples them on the simulation's clock). The performer
// frames after it get no repair target, the hand is no longer a support (its y falls from 1) and
// the body drops from the bar to the floor.
TEST(LiveWorld, LivePerformerLetsGoOfTheBar) {
  const double let_go = 0.5;  // [s]
  control::SimulationSpec spec = LettingGo(Vec3(0, 0, 2.24), let_go);
  control::CharacterSetup& setup = spec.characters[0];
  const int hand = setup.grips[0].body;
  const int knee = setup.body.body(anim::Segment::kShankLeft).joint;
  auto policy = control::CreateLsPolicy(setup);
  ASSERT_TRUE(policy) << policy.error().message();
  setup.motion = control::ApplyLsPolicy(*policy, setup.motion);
  // a grip on a body the character does not have is refused, naming the character
  control::CharacterSetup stray = setup;
  stray.grips[0].body = stray.body.num_bodies();
  auto refused = control::CreateLsPolicy(stray);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().where, stray.name) << refused.error().message();
  auto live = LiveWorld::Create(std::move(spec));
  ASSERT_TRUE(live) << live.error().message();
  const anim::Motion& clip = testing::WalkClip();
  const int first = anim::LeadingPoseFrames(clip);
  const double step = 1.0 / clip.frame_rate;
  double held_worst = 0, free_farthest = 0, hanging_root = 0, lowest_root = 1e9, free_hand_y = 1;
  double landed_leg_x = 1, landed_root_example = 1;  // the least after landing
  int touching_frames = 0;
  for (int f = 0; f < 45; ++f) {
    const double t = live->time();
    live->SetLivePose(0, FrameOf(clip, first + f, f), clip.frame_rate);
    const control::LsFrame* lf = live->ls_frame(0);
    ASSERT_NE(lf, nullptr);
    EXPECT_EQ(lf->targets.size(), t < let_go ? 1u : 0u) << t;
    // the feet the simulated body landed on are constrained for it (the walker's are)
    ASSERT_EQ(lf->touching.size(), 5u);
    if (t < let_go) {
      EXPECT_EQ(lf->touching[3] + lf->touching[4], 0) << t;
      EXPECT_EQ(lf->x[knee], 1.0) << t;
    } else if (lf->touching[3]) {
      ++touching_frames;
      landed_leg_x = std::min(landed_leg_x, lf->x[knee]);
      landed_root_example = std::min(landed_root_example, lf->root_example);
    }
    for (int s = 0; s < static_cast<int>(step / live->spec().timestep); ++s) {
      live->Step();
      const control::CharacterMetrics& m = live->simulation().metrics(0);
      ASSERT_EQ(m.grip_distances.size(), 1u);
      if (live->time() < let_go) {
        held_worst = std::max(held_worst, m.grip_distances[0]);
        hanging_root = m.root_height;
      } else {
        free_farthest = std::max(free_farthest, m.grip_distances[0]);
        lowest_root = std::min(lowest_root, m.root_height);
      }
      if (live->time() > let_go + 0.3) free_hand_y = std::min(free_hand_y, m.y[hand]);
    }
  }
  RecordProperty("free_hand_from_bar_max_m", std::to_string(free_farthest));
  RecordProperty("pelvis_drop_m", std::to_string(hanging_root - lowest_root));
  EXPECT_LT(held_worst, 0.01) << "the wrist left the bar before letting go";
  EXPECT_GT(free_farthest, 0.3) << "the hand did not come away from the bar";
  // the walker's legs are planted, so the character lands on its feet: the pelvis drops by
  // the ~0.3 m the hanging feet were above the floor
  EXPECT_GT(hanging_root - lowest_root, 0.2) << "the body did not drop";
  EXPECT_LT(free_hand_y, 0.5) << "the hand that let go is still a support";
  RecordProperty("landed_leg_x_min", std::to_string(landed_leg_x));
  EXPECT_GT(touching_frames, 5);
  EXPECT_LT(landed_leg_x, 0.05) << "the landed leg still follows the example";
  EXPECT_LT(landed_root_example, 0.05);
}

// The same character before any performer connects (`tandem serve examples/hang_letgo.toml`
// with no one streaming): the scene's walker drives it, composed as the simulation reaches each
// frame with what the body touches (ScenePerformer, control::LsStream). Without that the
// world played the motion composed up front, where the landed feet were never touching, so the
// legs kept following the hanging example (x = 1) on the floor.
TEST(LiveWorld, UndrivenLsCharacterLandsOnTheFeetItTouchesWith) {
  const double let_go = 0.5;  // [s]
  control::SimulationSpec spec = LettingGo(Vec3(0, 0, 2.24), let_go);
  control::CharacterSetup& setup = spec.characters[0];
  const int knee = setup.body.body(anim::Segment::kShankLeft).joint;
  // as scene setup makes it: the scene motion composed up front (the start state), the
  // performer's motion kept to compose from again
  auto policy = control::CreateLsPolicy(setup);
  ASSERT_TRUE(policy) << policy.error().message();
  const anim::Motion performer = setup.motion;
  setup.motion = control::ApplyLsPolicy(*policy, setup.motion);
  const control::SimulationSpec upfront = spec;
  std::vector<std::optional<ScenePerformer>> scene(1);
  scene[0] = ScenePerformer{.motion = performer};
  auto live = LiveWorld::Create(std::move(spec), {}, {}, std::move(scene));
  ASSERT_TRUE(live) << live.error().message();
  auto old = LiveWorld::Create(upfront);
  ASSERT_TRUE(old) << old.error().message();
  EXPECT_EQ(old->ls_frame(0), nullptr);
  double hanging_root = 0, lowest_root = 1e9;
  std::vector<double> touching_x;  // x on the left leg at the steps its foot touches, landed
  while (live->time() < 2.5) {
    live->Step();
    old->Step();
    const control::LsFrame* lf = live->ls_frame(0);
    ASSERT_NE(lf, nullptr) << live->time();
    ASSERT_EQ(lf->touching.size(), 5u);
    const double root = live->simulation().metrics(0).root_height;
    if (live->time() < let_go) {
      EXPECT_EQ(lf->x[knee], 1.0) << live->time();
      hanging_root = root;
    } else {
      lowest_root = std::min(lowest_root, root);
    }
    if (live->time() > 1.5) {
      // the walker's foot swings free too: x rises over each swing and falls once it touches
      if (lf->touching[3]) touching_x.push_back(lf->x[knee]);
    }
  }
  // the state message tells the viewer the same policy
  const auto state = nlohmann::json::parse(live->StateJson(1, false, 0));
  const auto& ls = state["characters"][0]["ls"];
  ASSERT_TRUE(ls.is_object()) << state.dump();
  EXPECT_EQ(ls["following"], nullptr);
  const testing::ErrorSpread x = testing::SpreadOf(touching_x);
  RecordProperty("touching_leg_x_median", std::to_string(x.median));
  RecordProperty("pelvis_drop_m", std::to_string(hanging_root - lowest_root));
  RecordProperty("pelvis_end_m", std::to_string(live->simulation().metrics(0).root_height));
  RecordProperty("upfront_pelvis_end_m", std::to_string(old->simulation().metrics(0).root_height));
  EXPECT_GT(touching_x.size(), 100u) << "the landed foot is not touching";
  EXPECT_LT(x.median, 0.05) << "the landed leg still follows the example";
  EXPECT_GT(hanging_root - lowest_root, 0.2) << "the body did not drop";
  EXPECT_FALSE(live->simulation().metrics(0).has_fallen);
  // a reset composes the scene performer again from its first frame: hanging, legs on the example
  ASSERT_TRUE(live->Apply(ResetCommand{}));
  while (live->time() < 0.3) live->Step();
  const control::LsFrame* again = live->ls_frame(0);
  ASSERT_NE(again, nullptr);
  EXPECT_EQ(again->x[knee], 1.0);
  EXPECT_EQ(again->touching[3], 0);
  EXPECT_GT(live->simulation().metrics(0).root_height, hanging_root - 0.05);
}

// Issue 5: a recognizer following the live performer drives q_exp. The character's example is
// a shared Bandai take raising the right hand; the performer streams the same take 1.4 times as
// fast. While the clock follows, the policy's example time is where the performer is in it.
TEST(LiveWorld, RecognizedPhaseDrivesTheExampleOfALivePerformer) {
  auto read = io::ReadBvh(testing::MocapDir() / "bandai2_raise-up-right-hand_normal_001.bvh");
  ASSERT_TRUE(read) << read.error().message();
  const anim::Motion& clip = read->motion;
  // the model, as `tandem recognize train` would make it from this one take
  auto track = recognition::ComputeFeatures(clip, {}, "raise");
  ASSERT_TRUE(track) << track.error().message();
  const auto [first, last] = recognition::ActiveRange(*track);
  const std::vector<recognition::ActionExample> examples = {{"raise", *track, first, last}};
  auto model = recognition::TrainRecognizer(examples, {}, {}, {});
  ASSERT_TRUE(model) << model.error().message();
  // the character: the take itself, its LS example the take (leading pose dropped)
  auto setup = control::PrepareCharacter("actor", clip);
  ASSERT_TRUE(setup) << setup.error().message();
  setup->controller = control::ControllerKind::kKinematic;
  control::LsPolicySpec ls{.body = setup->body,
                           .skeleton = setup->motion.skeleton,
                           .reference = setup->motion.frame(0),
                           .example = setup->motion};
  setup->ls = std::move(ls);
  control::SimulationSpec spec;
  spec.characters.push_back(std::move(*setup));
  const double lead = anim::LeadingPoseFrames(clip) / clip.frame_rate;
  const double floor = anim::EstimateFloorHeight(spec.characters[0].body, clip);
  std::vector<std::optional<recognition::PhaseFollowerSpec>> follow(1);
  follow[0] =
      recognition::PhaseFollowerSpec{.model = *model, .action = "raise", .clock_origin = lead};
  auto live = LiveWorld::Create(std::move(spec), {Transform{Quat::Identity(), Vec3(0, 0, -floor)}},
                                std::move(follow));
  ASSERT_TRUE(live) << live.error().message();
  ASSERT_NE(live->follower(0), nullptr);
  // the performer at 1.4x, one frame per capture frame
  const double tempo = 1.4;
  std::vector<double> errors;
  int frames = 0;
  int states_following = 0;  // state messages whose "ls" says the recognizer follows
  for (int i = 0; lead + tempo * i / clip.frame_rate <= clip.duration(); ++i, ++frames) {
    const anim::Pose pose = anim::SampleMotion(clip, lead + tempo * i / clip.frame_rate);
    PoseFrame frame{.seq = static_cast<std::uint32_t>(i),
                    .root = pose.translations[0],
                    .rotations = pose.rotations};
    live->SetLivePose(0, frame, clip.frame_rate);
    const control::LsFrame* lf = live->ls_frame(0);
    ASSERT_NE(lf, nullptr);
    if (live->follower(0)->clock().following()) {
      errors.push_back(std::abs(lf->example_time - tempo * i / clip.frame_rate));
    }
    if (i % 10 == 0) {
      live->Step();
      // what the viewer is told (docs/protocol.md "ls"): the policy's own figures
      const auto state = nlohmann::json::parse(live->StateJson(1, false, i));
      const auto& ls = state["characters"][0]["ls"];
      ASSERT_TRUE(ls.is_object()) << state.dump();
      EXPECT_EQ(ls["action"], "raise");
      EXPECT_EQ(ls["following"].get<bool>(), live->follower(0)->clock().following());
      EXPECT_NEAR(ls["example_time"].get<double>(), lf->example_time, 1e-4);
      ASSERT_EQ(ls["x"].size(), live->spec().characters[0].body.bodies.size());
      for (const auto& x : ls["x"]) EXPECT_TRUE(x.get<double>() >= 0 && x.get<double>() <= 1);
      states_following += ls["following"].get<bool>();
    }
  }
  EXPECT_GT(states_following, 0);
  ASSERT_GT(static_cast<int>(errors.size()), frames / 3);
  const testing::ErrorSpread spread = testing::SpreadOf(errors);
  RecordProperty("median_s", std::to_string(spread.median));
  RecordProperty("p90_s", std::to_string(spread.p90));
  EXPECT_LT(spread.median, 0.1);
  EXPECT_LT(spread.p90, 0.15);
  // a follower for a character without an LS policy is refused, naming it
  std::vector<std::optional<recognition::PhaseFollowerSpec>> stray(1);
  stray[0] = recognition::PhaseFollowerSpec{.model = *model, .action = "raise"};
  auto refused = LiveWorld::Create(testing::WalkSpec(1), {}, std::move(stray));
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().where.find("actor"), std::string::npos) << refused.error().message();
}

// The supervisor under the live server (issue 16): a performer's character under a "motion"
// controller follows the stream; a push knocks it over (y = 0 follow-through), it protects
// itself, gets up on a get-up capture and is handed back to the performer, who kept streaming.
TEST(LiveWorld, APerformersCharacterIsKnockedOverGetsUpAndFollowsAgain) {
  const std::filesystem::path mocap = testing::MocapDir();
  const std::string text =
      fmt::format(R"(
[[character]]
name = "actor"
motion = "{}"
controller = "kd"
  [character.kd]
  y = 0.0
  [character.supervisor]
  start = "performer"
  [[character.controllers]]
  name = "performer"
  type = "motion"
  threshold = 0.5
  [[character.controllers]]
  name = "protect"
  type = "protective"
  settle_time = 0.5
  [[character.controllers]]
  name = "getup"
  clips = ["{}", "{}"]
  threshold = 0.8
)",
                  (testing::SourceDir() / "examples" / "stand_wave.bvh").string(),
                  (mocap / "cmu_140_09_getup_30fps.bvh").string(),
                  (mocap / "cmu_140_02_getup_prone_30fps.bvh").string());
  auto scene = io::ParseScene(text, "/test/live_getup.toml");
  ASSERT_TRUE(scene) << scene.error().message();
  auto built = runtime::BuildSimulationSpec(*scene);
  ASSERT_TRUE(built) << built.error().message();
  auto live = LiveWorld::Create(std::move(built->spec), std::move(built->placements), {}, {},
                                std::move(built->supervisors));
  ASSERT_TRUE(live) << live.error().message();
  // the performer streams the scene's own capture, looped, at its rate for 14 s
  auto clip = io::ReadBvh(testing::SourceDir() / "examples" / "stand_wave.bvh");
  ASSERT_TRUE(clip) << clip.error().message();
  const anim::Motion& m = clip->motion;
  const int steps_per_frame =
      static_cast<int>(std::lround(1.0 / m.frame_rate / live->spec().timestep));
  std::vector<std::string> switches;
  std::string last_controller;
  double performer_error = 1e9;
  for (int f = 0; f < static_cast<int>(14 * m.frame_rate); ++f) {
    live->SetLivePose(0, FrameOf(m, f % m.num_frames, f), m.frame_rate);
    if (f == static_cast<int>(1.0 * m.frame_rate)) {
      ASSERT_TRUE(live->Apply(PushCommand{
          .character = "actor", .body = "thorax", .force = Vec3(0, 500, 0), .duration = 0.3}));
    }
    for (int s = 0; s < steps_per_frame; ++s) live->Step();
    const auto state = nlohmann::json::parse(live->StateJson(1, false, f));
    for (const auto& e : state["events"]) {
      if (e["kind"] == "controller_switch") {
        const std::string d = e["detail"];
        switches.push_back(d.substr(0, d.find(':')));
      }
    }
    last_controller = state["characters"][0]["controller"];
    if (last_controller == "performer") performer_error = live->tracking_error(0);
  }
  ASSERT_GE(switches.size(), 4u) << ::testing::PrintToString(switches);
  EXPECT_EQ(switches[0], "K->D performer -> performer.tracking");
  EXPECT_EQ(switches[1], "D->D performer.tracking -> protect");
  EXPECT_EQ(switches[2], "D->K protect -> getup");
  EXPECT_EQ(switches.back(), "K->K getup -> performer");
  EXPECT_EQ(last_controller, "performer");
  // back on the stream: the body follows the performer's pose, placed where it got up
  EXPECT_LT(performer_error, 0.05);
  EXPECT_TRUE(live->live(0));
}

}  // namespace
}  // namespace tandem::server
