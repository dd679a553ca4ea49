// The reader on the variations real files contain, each with a known answer.
#include <gtest/gtest.h>

#include "tandem/anim/kinematics.h"
#include "tandem/io/bvh.h"

namespace tandem::io {
namespace {

constexpr double kDeg = kPi / 180.0;

// Two joints in metres: a root with 6 channels and a child 1 unit up the file's Y axis.
constexpr std::string_view kTwoJoints =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "\tOFFSET 0 0 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\tJOINT Spine\n"
    "\t{\n"
    "\t\tOFFSET 0 1 0\n"
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "\t\tEnd Site\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 0.5 0\n"
    "\t\t}\n"
    "\t}\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.5\n"
    "1 2 3 0 0 0 0 0 0\n"
    "1 2 3 90 0 0 0 0 0\n";

BvhReadOptions Metres() { return BvhReadOptions{.scale = 1.0}; }

TEST(BvhReadTest, ConvertsYUpToZUp) {
  auto clip = ParseBvh(kTwoJoints, "two.bvh", Metres());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  const anim::Motion& m = clip->motion;
  ASSERT_EQ(m.num_joints(), 2);
  EXPECT_EQ(m.num_frames, 2);
  EXPECT_DOUBLE_EQ(m.frame_rate, 2.0);
  // file (x, y, z) -> world (x, -z, y)
  EXPECT_LT((m.skeleton.rest_offsets[1] - Vec3(0, 0, 1)).norm(), 1e-12);
  EXPECT_LT((m.translation_frames()(0, 0) - Vec3(1, -3, 2)).norm(), 1e-12);
  // a 90 degree Zrotation in the file turns the file's +Y (world +Z) towards file -X
  const auto world = anim::ForwardKinematics(m.skeleton, m.frame(1));
  EXPECT_LT((world[1].translation - Vec3(1 - 1, -3, 2)).norm(), 1e-12);
  const auto tips = anim::EndSitePositions(m.skeleton, world);
  EXPECT_LT((tips[0] - Vec3(-0.5, -3, 2)).norm(), 1e-12);
}

TEST(BvhReadTest, CrlfTabsBlankLinesAndScientificNotation) {
  std::string text;
  for (char c : kTwoJoints) {
    if (c == '\n')
      text += "\r\n";
    else
      text += c;
  }
  // blank lines and odd spacing in the header and between frames
  text.replace(text.find("Frames: 2"), 9, "Frames:\t\t2");
  text.replace(text.find("Frame Time: 0.5"), 15, "Frame   Time :  5e-1");
  text.replace(text.find("1 2 3 90"), 8, "\r\n   \t\r\n1e0\t2.0E+00   +3 9.0e1");
  auto clip = ParseBvh(text, "crlf.bvh", Metres());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  EXPECT_EQ(clip->motion.num_frames, 2);
  EXPECT_DOUBLE_EQ(clip->motion.frame_rate, 2.0);
  EXPECT_LT(QuatAngularDistance(clip->motion.rotation_frames()(1, 0), AxisRotation(1, -90 * kDeg)),
            1e-12);
}

TEST(BvhReadTest, LoneCarriageReturnLineEnds) {
  std::string text(kTwoJoints);
  for (char& c : text) {
    if (c == '\n') c = '\r';
  }
  auto clip = ParseBvh(text, "mac.bvh", Metres());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  EXPECT_EQ(clip->motion.num_frames, 2);
}

TEST(BvhReadTest, FrameTimeWithoutLeadingZeroAndNoFinalNewline) {
  std::string text(kTwoJoints);
  text.replace(text.find("0.5\n"), 4, ".5\n");
  text.pop_back();
  auto clip = ParseBvh(text, "t.bvh", Metres());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  EXPECT_EQ(clip->motion.num_frames, 2);
  EXPECT_DOUBLE_EQ(clip->info.frame_time, 0.5);
}

TEST(BvhReadTest, ChannelOrderIsHonoured) {
  // the same two rotations in two orders give different results: R = Rx(90) Ry(90) vs Ry Rx
  const std::string xy =
      "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation Yrotation\n}\nMOTION\nFrames: 1\n"
      "Frame Time: 1\n90 90\n";
  std::string yx = xy;
  yx.replace(yx.find("Xrotation Yrotation"), 19, "Yrotation Xrotation");
  auto a = ParseBvh(xy, "xy.bvh", Metres());
  auto b = ParseBvh(yx, "yx.bvh", Metres());
  ASSERT_TRUE(a.ok() && b.ok());
  // in world axes: file X is X, file Y is Z
  const Quat qa = AxisRotation(0, kPi / 2) * AxisRotation(2, kPi / 2);
  const Quat qb = AxisRotation(2, kPi / 2) * AxisRotation(0, kPi / 2);
  EXPECT_LT(QuatAngularDistance(a->motion.rotation_frames()(0, 0), qa), 1e-12);
  EXPECT_LT(QuatAngularDistance(b->motion.rotation_frames()(0, 0), qb), 1e-12);
  EXPECT_GT(QuatAngularDistance(qa, qb), 0.1);
}

TEST(BvhReadTest, RotationChannelsBeforePositionChannels) {
  const std::string text =
      "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\n"
      "CHANNELS 6 Zrotation Xrotation Yrotation Xposition Yposition Zposition\n"
      "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.04\n0 0 0 4 5 6\n";
  auto clip = ParseBvh(text, "rf.bvh", Metres());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  EXPECT_LT((clip->motion.translation_frames()(0, 0) - Vec3(4, -6, 5)).norm(), 1e-12);
}

TEST(BvhReadTest, RootPositionAddsToOffsetOtherJointsReplaceIt) {
  const std::string text =
      "HIERARCHY\nROOT r\n{\nOFFSET 0 100 0\nCHANNELS 3 Xposition Yposition Zposition\n"
      "JOINT c\n{\nOFFSET 0 10 0\nCHANNELS 3 Xposition Yposition Zposition\n"
      "End Site\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3 4 5 6\n";
  auto clip = ParseBvh(text, "pos.bvh", Metres());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  // root: offset (0, 100, 0) + (1, 2, 3) in the file -> world (1, -3, 102)
  EXPECT_LT((clip->motion.translation_frames()(0, 0) - Vec3(1, -3, 102)).norm(), 1e-12);
  // child: (4, 5, 6) replaces its offset -> world (4, -6, 5)
  EXPECT_LT((clip->motion.translation_frames()(0, 1) - Vec3(4, -6, 5)).norm(), 1e-12);
}

TEST(BvhReadTest, NamesWithSpacesAndColonsAndBracesOnOneLine) {
  const std::string text =
      "HIERARCHY\nROOT mixamorig:Hips {\nOFFSET 0 0 0 CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "JOINT Left Up Leg { OFFSET 1 0 0 CHANNELS 0 End Site { OFFSET 0 -1 0 } }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n";
  auto clip = ParseBvh(text, "names.bvh", Metres());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  EXPECT_EQ(clip->motion.skeleton.names[0], "mixamorig:Hips");
  EXPECT_EQ(clip->motion.skeleton.names[1], "Left Up Leg");
  EXPECT_TRUE(clip->motion.skeleton.end_sites[1].has_value());
}

TEST(BvhReadTest, HundredsOfJoints) {
  std::string text =
      "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition "
      "Zposition Zrotation Xrotation Yrotation\n";
  const int n = 600;
  for (int i = 1; i < n; ++i) {
    text += "JOINT j" + std::to_string(i) +
            "\n{\nOFFSET 0 0.01 0\nCHANNELS 3 Zrotation "
            "Xrotation Yrotation\n";
  }
  text += "End Site\n{\nOFFSET 0 0.01 0\n}\n";
  for (int i = 0; i < n; ++i) text += "}\n";
  text += "MOTION\nFrames: 2\nFrame Time: 0.01\n";
  for (int f = 0; f < 2; ++f) {
    std::string line = "0 0 0 0 0 0";
    for (int i = 1; i < n; ++i) line += " 1 2 3";
    text += line + "\n";
  }
  auto clip = ParseBvh(text, "deep.bvh", Metres());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  EXPECT_EQ(clip->motion.num_joints(), n);
  EXPECT_EQ(clip->motion.skeleton.parents[n - 1], n - 2);
}

TEST(BvhReadTest, DetectsUnitsFromHeight) {
  auto body = [](double unit_height) {
    const std::string h = std::to_string(unit_height / 2);
    return "HIERARCHY\nROOT hips\n{\nOFFSET 0 " + h +
           " 0\nCHANNELS 3 Xposition Yposition "
           "Zposition\nJOINT head\n{\nOFFSET 0 " +
           h +
           " 0\nCHANNELS 0\nEnd Site\n{\nOFFSET 0 "
           "0 0\n}\n}\nJOINT foot\n{\nOFFSET 0 -" +
           h +
           " 0\nCHANNELS 0\nEnd Site\n{\nOFFSET 0 "
           "0 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n";
  };
  struct Case {
    double height;
    LengthUnit unit;
  };
  for (const Case& c : {Case{1.75, LengthUnit::kMetres}, Case{172, LengthUnit::kCentimetres},
                        Case{68, LengthUnit::kInches}, Case{30, LengthUnit::kCmu}}) {
    auto clip = ParseBvh(body(c.height), "u.bvh");
    ASSERT_TRUE(clip.ok()) << clip.error().message();
    EXPECT_EQ(clip->info.unit, c.unit) << c.height;
    EXPECT_NEAR(clip->info.rest_height_file_units, c.height, 1e-9);
    EXPECT_FALSE(clip->info.scale_from_user);
  }
  auto forced = ParseBvh(body(172), "u.bvh", BvhReadOptions{.scale = 0.0254});
  ASSERT_TRUE(forced.ok());
  EXPECT_EQ(forced->info.unit, LengthUnit::kInches);
  EXPECT_TRUE(forced->info.scale_from_user);
  EXPECT_NEAR(forced->motion.skeleton.rest_offsets[1].z(), 86 * 0.0254, 1e-12);
}

TEST(BvhReadTest, WarnsAboutTextAfterDeclaredFrames) {
  std::string text(kTwoJoints);
  text += "1 2 3 0 0 0 0 0 0\n";
  auto clip = ParseBvh(text, "extra.bvh", Metres());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  EXPECT_EQ(clip->motion.num_frames, 2);
  ASSERT_EQ(clip->info.warnings.size(), 1u);
  EXPECT_NE(clip->info.warnings[0].find("line 21"), std::string::npos) << clip->info.warnings[0];
}

}  // namespace
}  // namespace tandem::io
