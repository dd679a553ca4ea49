// The capture preparation that puts a character's feet on its floor: leading pasted-on poses,
// the floor's plane, the resting feet planted on it, loops that carry their travel over.
#include "tandem/anim/floor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "mocap_data.h"
#include "tandem/anim/ik.h"
#include "tandem/anim/kinematics.h"
#include "tandem/anim/loop.h"
#include "tandem/anim/sampling.h"
#include "tandem/io/bvh.h"

namespace tandem::anim {
namespace {

Motion Read(const std::filesystem::path& path) {
  auto clip = io::ReadBvh(path);
  EXPECT_TRUE(clip.ok()) << clip.error().message();
  return clip ? clip->motion : Motion{};
}

Motion Shared(const std::string& name) { return Read(tandem::testing::MocapDir() / name); }

Motion Own(const std::string& name) {
  return Read(tandem::testing::SourceDir() / "examples" / name);
}

Motion WithoutLead(const Motion& m) {
  const int lead = LeadingPoseFrames(m);
  return lead > 0 ? ExtractRange(m, lead / m.frame_rate, m.duration()) : m;
}

// Per frame, the lowest point of each foot where the foot rests (slow and near the floor).
std::vector<double> RestingHeights(const BodyModel& body, const Motion& m) {
  const auto world = ForwardKinematicsClip(m);
  const std::size_t nj = m.num_joints();
  std::vector<double> out;
  for (Segment s : {Segment::kFootLeft, Segment::kFootRight}) {
    const Body& foot = body.body(s);
    for (int f = 1; f + 1 < m.num_frames; ++f) {
      const Vec3 a = world[(f - 1) * nj + foot.joint].translation;
      const Vec3 b = world[(f + 1) * nj + foot.joint].translation;
      const double h = LowestPoint(foot, world[f * nj + foot.joint]);
      if ((b - a).norm() * m.frame_rate / 2 < 0.2 && std::abs(h) < 0.04) out.push_back(h);
    }
  }
  return out;
}

// The CMU Daz-friendly release starts with the rig's rest pose and eases into the motion over
// four frames at up to 36 m/s; all of it is a lead-in, on every such file, and none elsewhere.
TEST(LeadingPoseFrames, SkipsTheRestPoseAndItsLeadIn) {
  EXPECT_EQ(LeadingPoseFrames(Shared("cmu_07_01_walk.bvh")), 5);
  EXPECT_EQ(LeadingPoseFrames(Shared("cmu_09_01_run.bvh")), 4);
  EXPECT_EQ(LeadingPoseFrames(Shared("cmu_60_10_salsa_take10_personA_scaled.bvh")), 5);
  EXPECT_EQ(LeadingPoseFrames(Shared("cmu_12_01_walk_mbrelease.bvh")), 1);  // a single T-pose
  EXPECT_EQ(LeadingPoseFrames(Shared("bandai2_walk_normal_001.bvh")), 0);
  EXPECT_EQ(LeadingPoseFrames(Shared("bandai1_dash_normal_001.bvh")), 0);  // fast from the start
  EXPECT_EQ(LeadingPoseFrames(Own("walk_wave.bvh")), 0);
}

// The same shape authored on a rig none of the shared files has: the clip's rest pose pasted in
// front of it, then at 120 fps with three frames of blend into the clip (a converter's lead-in).
TEST(LeadingPoseFrames, FindsAPastedPoseOnAnyRig) {
  const auto paste = [](const Motion& clean, int blend_frames) {
    const Pose rest = RestPose(clean.skeleton);
    Motion pasted{.skeleton = clean.skeleton, .frame_rate = clean.frame_rate};
    for (int k = 0; k <= blend_frames; ++k) {
      Pose p = clean.frame(0);
      const double w = static_cast<double>(k) / (blend_frames + 1);  // 0: the rest pose
      for (int j = 1; j < clean.num_joints(); ++j) {
        p.rotations[j] = rest.rotations[j].slerp(w, p.rotations[j]);
      }
      pasted.AppendFrame(p);
    }
    for (int f = 0; f < clean.num_frames; ++f) pasted.AppendFrame(clean.frame(f));
    return pasted;
  };
  const Motion clean = Own("walk_wave.bvh");
  EXPECT_EQ(LeadingPoseFrames(clean), 0);
  EXPECT_EQ(LeadingPoseFrames(paste(clean, 0)), 1);
  const Motion fast = ResampleMotion(clean, 120);
  EXPECT_EQ(LeadingPoseFrames(fast), 0);
  EXPECT_EQ(LeadingPoseFrames(paste(fast, 3)), 4);
}

// A floor tilted by a degree and lowered 7 cm is found again and levelled: the resting feet end
// on z = 0 within millimetres.
TEST(FitFloor, FindsATiltedFloorAndLevelsIt) {
  const Motion walk = WithoutLead(Shared("bandai2_walk_normal_001.bvh"));
  auto body = BuildBodyModel(walk);
  ASSERT_TRUE(body.ok()) << body.error().message();
  Motion tilted = walk;
  const Transform tilt{Quat(Eigen::AngleAxisd(1.0 * kPi / 180, Vec3::UnitX())),
                       Vec3(0.3, -0.2, -0.07)};
  MoveMotion(tilted, tilt);
  const Floor floor = FitFloor(*body, tilted);
  EXPECT_NEAR(floor.tilt, 1.0 * kPi / 180, 0.05 * kPi / 180);
  EXPECT_GT(floor.stance_samples, 100);
  MoveMotion(tilted, floor.level);
  const std::vector<double> heights = RestingHeights(*body, tilted);
  ASSERT_GT(heights.size(), 50u);
  for (double h : heights) EXPECT_LT(std::abs(h), 0.006);
}

// CMU 07_01's resting feet climb 6 cm over its 3 m walk: a 1.1 degree slope of the studio's
// floor, taken out; a clean Bandai take has none to take out.
TEST(FitFloor, TakesTheSlopeOutOfASlopedCapture) {
  const Motion cmu = WithoutLead(Shared("cmu_07_01_walk.bvh"));
  auto body = BuildBodyModel(cmu);
  ASSERT_TRUE(body.ok());
  const Floor floor = FitFloor(*body, cmu);
  RecordProperty("tilt_deg", std::to_string(floor.tilt * 180 / kPi));
  EXPECT_GT(floor.tilt * 180 / kPi, 0.9);
  EXPECT_LT(floor.tilt * 180 / kPi, 1.3);
  EXPECT_LT(floor.spread, 0.006);
  const Motion bandai = Shared("bandai2_walk_normal_001.bvh");
  auto bandai_body = BuildBodyModel(bandai);
  ASSERT_TRUE(bandai_body.ok());
  EXPECT_LT(FitFloor(*bandai_body, bandai).tilt * 180 / kPi, 0.1);
}

// A capture whose feet never rest (a dangle) gets the lowest point its feet reach.
TEST(FitFloor, AClipThatNeverStandsGetsItsLowestFoot) {
  const Motion hang = Own("hang_swing.bvh");
  auto body = BuildBodyModel(hang);
  ASSERT_TRUE(body.ok());
  Motion placed = hang;
  const Floor floor = FitFloor(*body, hang);
  MoveMotion(placed, floor.level);
  double lowest = 1e9;
  const auto world = ForwardKinematicsClip(placed);
  for (int f = 0; f < placed.num_frames; ++f) {
    double l = 0, r = 0;
    FootHeights(*body, std::span(world).subspan(f * placed.num_joints(), placed.num_joints()), l,
                r);
    lowest = std::min({lowest, l, r});
  }
  EXPECT_NEAR(lowest, 0.0, 0.01);
  EXPECT_DOUBLE_EQ(floor.tilt, 0.0);
}

// After levelling, CMU 08_01's stances still scatter by a centimetre or two about the plane (its
// markers slip); planted, every resting foot is on the floor within 5 mm.
TEST(PlantFeet, PutsEveryRestingFootOnTheFloor) {
  Motion m = WithoutLead(Shared("cmu_08_01_walk.bvh"));
  auto body = BuildBodyModel(m);
  ASSERT_TRUE(body.ok());
  MoveMotion(m, FitFloor(*body, m).level);
  const std::vector<double> before = RestingHeights(*body, m);
  const double spread_before = *std::max_element(before.begin(), before.end()) -
                               *std::min_element(before.begin(), before.end());
  const Planting planting = PlantFeet(*body, m);
  const std::vector<double> after = RestingHeights(*body, m);
  ASSERT_GT(after.size(), 30u);
  double worst = 0;
  for (double h : after) worst = std::max(worst, std::abs(h));
  RecordProperty("spread_before_cm", std::to_string(100 * spread_before));
  RecordProperty("worst_after_mm", std::to_string(1000 * worst));
  EXPECT_GT(spread_before, 0.02);
  EXPECT_LT(worst, 0.006);  // its height averaged over 40 ms of the stance
  RecordProperty("resting_samples", std::to_string(after.size()));
  EXPECT_GT(planting.stance_frames[0], 30);
  EXPECT_GT(planting.stance_frames[1], 30);
  EXPECT_LT(planting.max_correction, 0.04);
  EXPECT_LT(planting.max_miss, 0.001);
}

// A captured swing skims the floor by millimetres (the Bandai walks' feet pass 3 to 8 mm above
// it at 3 m/s before they land); planted, a foot that moves clears it by swing_clearance while
// the stances stay on it.
TEST(PlantFeet, ASwingingFootClearsTheFloor) {
  Motion m = Shared("bandai2_walk_normal_001.bvh");
  auto body = BuildBodyModel(m);
  ASSERT_TRUE(body.ok());
  MoveMotion(m, FitFloor(*body, m).level);
  const FloorOptions options;
  // per frame and foot: the lowest point, and the speed of the slowest joint the foot carries
  const auto swing = [&](const Motion& motion, std::vector<double>& heights) {
    const auto world = ForwardKinematicsClip(motion);
    const std::size_t nj = motion.num_joints();
    std::vector<double> speeds;
    for (Segment s : {Segment::kFootLeft, Segment::kFootRight}) {
      const Body& foot = body->body(s);
      std::vector<int> carried{foot.joint};
      for (int j = foot.joint + 1; j < motion.num_joints(); ++j) {
        if (std::find(carried.begin(), carried.end(), motion.skeleton.parents[j]) !=
            carried.end()) {
          carried.push_back(j);
        }
      }
      for (int f = 1; f + 1 < motion.num_frames; ++f) {
        double slowest = 1e9;
        for (int j : carried) {
          const Vec3 d = world[(f + 1) * nj + j].translation - world[(f - 1) * nj + j].translation;
          slowest = std::min(slowest, d.norm() * motion.frame_rate / 2);
        }
        speeds.push_back(slowest);
        heights.push_back(LowestPoint(foot, world[f * nj + foot.joint]));
      }
    }
    return speeds;
  };
  std::vector<double> before, after;
  const std::vector<double> speed = swing(m, before);
  const Planting planting = PlantFeet(*body, m, options);
  swing(m, after);
  int fast = 0, skimming = 0, low_after = 0;
  for (std::size_t i = 0; i < speed.size(); ++i) {
    if (speed[i] < options.swing_speed) continue;
    ++fast;
    skimming += before[i] < 0.01;
    low_after += after[i] < options.swing_clearance - 0.002;
  }
  RecordProperty("fast_frames", std::to_string(fast));
  RecordProperty("skimming_before", std::to_string(skimming));
  RecordProperty("max_swing_lift_cm", std::to_string(100 * planting.max_swing_lift));
  EXPECT_GT(skimming, 0) << "the capture's swing does not skim its floor";
  EXPECT_EQ(low_after, 0) << "of " << fast << " fast frames";
  EXPECT_GT(planting.lifted_swing_frames[0] + planting.lifted_swing_frames[1], 0);
  EXPECT_LT(planting.max_swing_lift, options.swing_clearance + 0.01);
}

TEST(FootContacts, LongestFlightOfARunAndAWalk) {
  for (const auto& [name, lo, hi] : {std::tuple{"bandai2_run_normal_001.bvh", 0.1, 0.35},
                                     {"bandai2_walk_normal_001.bvh", 0.0, 0.0}}) {
    Motion m = Shared(name);
    auto body = BuildBodyModel(m);
    ASSERT_TRUE(body.ok());
    MoveMotion(m, FitFloor(*body, m).level);
    PlantFeet(*body, m);
    const double flight = DetectFootContacts(*body, m, 0.02).LongestFlight(m.frame_rate);
    EXPECT_GE(flight, lo) << name;
    EXPECT_LE(flight, hi) << name;
  }
}

TEST(SolveTwoBone, ReachesAGoalWithinReachAndStretchesTowardsOneBeyond) {
  const Vec3 hip(0, 0, 1), knee(0.05, 0, 0.55), ankle(0, 0, 0.1);
  const Vec3 axis = Vec3::UnitY();
  const auto reach = [&](const Vec3& goal) {
    const TwoBoneTurns t = SolveTwoBone(hip, knee, ankle, axis, goal);
    const Vec3 k = hip + t.hip * (knee - hip);
    const Vec3 a = hip + t.hip * (knee + t.knee * (ankle - knee) - hip);
    EXPECT_NEAR((k - hip).norm(), (knee - hip).norm(), 1e-12);
    EXPECT_NEAR((a - k).norm(), (ankle - knee).norm(), 1e-12);
    return a;
  };
  for (const Vec3& goal : {Vec3(0.1, 0, 0.2), Vec3(0, 0.05, 0.15), Vec3(-0.2, 0, 0.3)}) {
    EXPECT_LT((reach(goal) - goal).norm(), 1e-9);
  }
  // beyond full stretch: the straight leg points at the goal
  const Vec3 far(0, 0, -1);
  const Vec3 a = reach(far);
  EXPECT_NEAR((a - hip).normalized().dot((far - hip).normalized()), 1.0, 1e-9);
}

// A looped walk: each cycle starts where the last ended, and the blended seam is as smooth as
// the clip's own frames.
TEST(MakeLoopable, CarriesTheTravelAndBlendsTheSeam) {
  Motion m = WithoutLead(Shared("bandai2_walk_normal_001.bvh"));
  auto body = BuildBodyModel(m);
  ASSERT_TRUE(body.ok());
  const int pelvis = body->bodies[0].joint;
  const Transform displacement = MakeLoopable(m, pelvis, 0.3);
  EXPECT_GT(displacement.translation.norm(), 1.0) << "a walk travels";
  // the last frame is the first one displaced, every joint of the body (a rig's floor-level root
  // above the pelvis is not part of it), and the frames before it move as the clip's own do
  const auto world = ForwardKinematicsClip(m);
  const int nj = m.num_joints();
  const auto at = [&](int f, int j) { return world[f * nj + j].translation; };
  std::vector<bool> body_joint(nj, false);
  for (int j = 0; j < nj; ++j) {
    body_joint[j] =
        j == pelvis || (m.skeleton.parents[j] >= 0 && body_joint[m.skeleton.parents[j]]);
  }
  const int end = m.num_frames - 1;
  double seam = 0, blended_step = 0, own_step = 0;
  for (int j = 0; j < nj; ++j) {
    if (!body_joint[j]) continue;
    seam = std::max(seam, (at(end, j) - displacement.Apply(at(0, j))).norm());
    for (int f = end - 9; f <= end; ++f) {
      blended_step = std::max(blended_step, (at(f, j) - at(f - 1, j)).norm());
    }
    for (int f = 1; f < end - 10; ++f)
      own_step = std::max(own_step, (at(f, j) - at(f - 1, j)).norm());
  }
  EXPECT_LT(seam, 1e-6);
  EXPECT_LT(blended_step, 1.2 * own_step);
  EXPECT_DOUBLE_EQ(RepeatDisplacement(displacement, 0).translation.norm(), 0.0);
  EXPECT_NEAR(RepeatDisplacement(displacement, 3).translation.norm(),
              (displacement * displacement * displacement).translation.norm(), 1e-9);
}

}  // namespace
}  // namespace tandem::anim
