// Eq. 1's features and the clip controller's bid on the project's own walk; the reflex's watch.
#include <gtest/gtest.h>

#include "mocap_data.h"
#include "tandem/control/simulation.h"
#include "tandem/controllers/clip_controller.h"
#include "tandem/controllers/pose_features.h"
#include "tandem/controllers/reflex.h"
#include "tandem/io/bvh.h"

namespace tandem::controllers {
namespace {

control::CharacterSetup Walker() {
  auto bvh = io::ReadBvh(testing::SourceDir() / "examples" / "walk_wave.bvh");
  EXPECT_TRUE(bvh.ok());
  auto setup = control::PrepareCharacter("walker", bvh->motion);
  EXPECT_TRUE(setup.ok());
  return std::move(*setup);
}

// Global translation and heading are not in Eq. 1: the same pose anywhere, facing anywhere, has
// the same features, but for its height above the floor.
TEST(PoseFeaturesTest, LeaveOutWhereTheCharacterStandsAndFaces) {
  const control::CharacterSetup w = Walker();
  const physics::KinematicState s = physics::SampleKinematicState(w.body, w.motion, 1.0);
  physics::KinematicState moved = s;
  const Transform move{Quat(Eigen::AngleAxisd(2.1, Vec3::UnitZ())), Vec3(3, -4, 0.5)};  // 0.5 up
  for (std::size_t b = 0; b < s.bodies_w.size(); ++b) {
    moved.bodies_w[b] = move * s.bodies_w[b];
    moved.linear_velocities_w[b] = move.rotation * s.linear_velocities_w[b];
    moved.angular_velocities_w[b] = move.rotation * s.angular_velocities_w[b];
  }
  const int dims = FeatureSize(w.body);
  std::vector<double> a(dims), b(dims);
  PoseFeatures(w.body, s, a);
  PoseFeatures(w.body, moved, b);
  for (int k = 0; k + 1 < dims; ++k) EXPECT_NEAR(a[k], b[k], 1e-9) << k;
  EXPECT_NEAR(b[dims - 1], a[dims - 1] + 0.5, 1e-9);  // the height above the floor is kept
  // a different time is a different pose
  PoseFeatures(w.body, physics::SampleKinematicState(w.body, w.motion, 1.4), b);
  double diff = 0;
  for (int k = 0; k < dims; ++k) diff += std::abs(a[k] - b[k]);
  EXPECT_GT(diff, 0.5);
}

TEST(PoseFeaturesTest, WeightsFavourTheTrunkAndSumToOne) {
  const control::CharacterSetup w = Walker();
  const std::vector<double> weights = FeatureWeights(w.body, DefaultSimilarityWeights());
  double positions = 0;
  for (int b = 0; b < w.body.num_bodies(); ++b) {
    for (int k = 0; k < 3; ++k) positions += weights[b * kFeaturesPerBody + k];
  }
  EXPECT_NEAR(positions, 1.0, 1e-12);
  const auto of = [&](anim::Segment s) {
    return weights[w.body.segment_to_body[static_cast<int>(s)] * kFeaturesPerBody];
  };
  EXPECT_GT(of(anim::Segment::kThorax), 5 * of(anim::Segment::kHandLeft));
}

// The clip bids for a state of its own with its own frame, and not for a pose it never has.
TEST(ClipControllerTest, BidsWithTheMatchingFrameUnderItsThreshold) {
  const control::CharacterSetup w = Walker();
  auto lib = ClipLibrary::Create(w.body, {w.motion}, {});
  ASSERT_TRUE(lib.ok()) << lib.error().message();
  ClipController walk("walk", *lib, {.threshold = 0.2});
  const int dims = FeatureSize(w.body);
  std::vector<double> features(dims);
  const int frame = 37;
  physics::KinematicTrack track;
  physics::KinematicState s;
  track.Sample(w.body, w.motion, frame / w.motion.frame_rate, s);
  physics::CharacterState state;
  state.bodies = s;
  PoseFeatures(w.body, s, features);
  CharacterView view{.time = 0, .body = &w.body, .state = &state, .features = features};
  const std::optional<Bid> bid = walk.CanActivate(view);
  ASSERT_TRUE(bid.has_value());
  EXPECT_EQ(bid->frame, frame);
  EXPECT_NEAR(bid->score, 0, 1e-9);
  // lying on its back (the pelvis turned a quarter about its left axis) is no walking frame
  std::vector<double> lying = features;
  for (int b = 0; b < 3; ++b) lying[b] = b == 0 ? 1.0 : 0.0;
  view.features = lying;
  EXPECT_FALSE(walk.CanActivate(view).has_value());
  // nor is sitting, 45 cm lower, with the joints of a stride
  std::vector<double> sitting = features;
  sitting.back() -= 0.45;
  view.features = sitting;
  EXPECT_FALSE(walk.CanActivate(view).has_value());

  EXPECT_FALSE(ClipLibrary::Create(w.body, {}, {}).ok());
  anim::Motion one = w.motion;
  one.num_frames = 1;
  EXPECT_FALSE(ClipLibrary::Create(w.body, {one}, {}).ok());
}

// The reflex sees a ball whose path reaches the head within its horizon, not one that misses,
// moves away, is slow or comes too late; the score is the time to the closest approach.
TEST(ReflexControllerTest, WatchesWhatFliesAtTheHead) {
  const control::CharacterSetup walker = Walker();
  physics::CharacterState state;
  physics::KinematicTrack track;
  track.Sample(walker.body, walker.motion, 0.0, state.bodies);
  for (auto& v : state.bodies.linear_velocities_w) v.setZero();
  for (const Transform& t : state.bodies.bodies_w) state.com_positions_w.push_back(t.translation);
  const int head = walker.body.segment_to_body[static_cast<int>(anim::Segment::kHead)];
  ASSERT_GE(head, 0);
  const Vec3 at = state.com_positions_w[head];
  ReflexController reflex("duck", walker.body, {.horizon = 0.6, .margin = 0.3});
  std::vector<ObjectView> objects(1);
  CharacterView view{.body = &walker.body, .state = &state};
  const auto watch = [&](const Vec3& from, const Vec3& velocity) {
    objects[0] = {.index = 0, .position = from, .velocity = velocity, .radius = 0.1};
    view.objects = objects;
    return reflex.Watch(view);
  };
  // 3 m ahead at 10 m/s, aimed to land on the head (leading gravity's drop over 0.3 s)
  const Vec3 v(-10, 0, 0.5 * 9.81 * 0.3);
  const auto threat = watch(at + Vec3(3, 0, 0), v);
  ASSERT_TRUE(threat);
  EXPECT_NEAR(threat->time, 0.3, 0.03);
  EXPECT_GT(threat->from.x(), 0.9);  // it comes from +x
  EXPECT_TRUE(reflex.CanActivate(view));
  EXPECT_FALSE(watch(at + Vec3(3, 1.0, 0), v));              // passes a metre to the side
  EXPECT_FALSE(watch(at + Vec3(3, 0, 0), -v));               // flies away
  EXPECT_FALSE(watch(at + Vec3(3, 0, 0), 0.1 * v));          // too slow to be a threat
  EXPECT_FALSE(watch(at + Vec3(9, 0, 0), Vec3(-10, 0, 4)));  // arrives after the horizon
  EXPECT_FALSE(reflex.CanActivate(view));
}

}  // namespace
}  // namespace tandem::controllers
