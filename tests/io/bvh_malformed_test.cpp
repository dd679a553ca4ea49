// Every malformed input is an Error naming the file, the line (and column) and the reason.
#include <gtest/gtest.h>

#include <string>

#include "tandem/io/bvh.h"

namespace tandem::io {
namespace {

// A valid file; each case below breaks one thing in it.
//  1 HIERARCHY
//  2 ROOT Hips
//  3 {
//  4   OFFSET 0 0 0
//  5   CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
//  6   JOINT Spine
//  7   {
//  8     OFFSET 0 1 0
//  9     CHANNELS 3 Zrotation Xrotation Yrotation
// 10     End Site
// 11     {
// 12       OFFSET 0 0.5 0
// 13     }
// 14   }
// 15 }
// 16 MOTION
// 17 Frames: 2
// 18 Frame Time: 0.5
// 19 1 2 3 0 0 0 0 0 0
// 20 1 2 3 90 0 0 0 0 0
const std::string kValid =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Spine\n"
    "  {\n"
    "    OFFSET 0 1 0\n"
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 0.5 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.5\n"
    "1 2 3 0 0 0 0 0 0\n"
    "1 2 3 90 0 0 0 0 0\n";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

struct Case {
  std::string name;
  std::string text;
  int line;            // expected error line
  int column;          // expected column, 0 = don't check
  std::string reason;  // a substring of the reason
};

std::vector<Case> Cases() {
  return {
      {"Empty", "", 1, 1, "expected 'HIERARCHY'"},
      {"NotBvh", "hello world\n", 1, 1, "expected 'HIERARCHY' at the start, found 'hello'"},
      {"MissingRoot", Replace(kValid, "ROOT Hips", "JOINT Hips"), 2, 1, "expected 'ROOT'"},
      {"MissingMotion", Replace(kValid, "MOTION\n", ""), 16, 1,
       "expected 'MOTION' after the hierarchy, found 'Frames:'"},
      {"TruncatedHierarchy", kValid.substr(0, kValid.find("  }\n}")), 14, 1,
       "unbalanced braces: end of file before the '}' closing the '{' of line 7"},
      {"ExtraClosingBrace", Replace(kValid, "}\nMOTION", "}\n}\nMOTION"), 16, 1,
       "unbalanced braces: '}' without a matching '{'"},
      {"MotionInsideJoint", Replace(kValid, "  }\n}\nMOTION", "  }\nMOTION"), 15, 1,
       "MOTION before the '}' closing the '{' of line 3"},
      {"UnknownChannel",
       Replace(kValid, "Zrotation Xrotation Yrotation\n    End",
               "Zrotation Xrotatoin Yrotation\n    End"),
       9, 26, "unknown channel name 'Xrotatoin'"},
      {"ChannelCountTooHigh", Replace(kValid, "CHANNELS 3", "CHANNELS 4"), 10, 5,
       "unknown channel name 'End'"},
      {"BadChannelCount", Replace(kValid, "CHANNELS 3", "CHANNELS three"), 9, 14,
       "CHANNELS needs a count from 0 to 6, found 'three'"},
      {"DuplicateJoint", Replace(kValid, "JOINT Spine", "JOINT Hips"), 6, 9,
       "duplicate joint name 'Hips'"},
      {"DuplicatePositionChannel", Replace(kValid, "Yposition Zposition", "Yposition Yposition"), 5,
       34, "channel Yposition listed twice"},
      {"NonNumericOffset", Replace(kValid, "OFFSET 0 1 0", "OFFSET 0 one 0"), 8, 14,
       "OFFSET needs 3 numbers: expected a number, found 'one'"},
      {"ShortOffset", Replace(kValid, "OFFSET 0 1 0", "OFFSET 0 1"), 9, 5,
       "OFFSET needs 3 numbers: expected a number, found 'CHANNELS'"},
      {"MissingFrames", Replace(kValid, "Frames: 2", "Frame: 2"), 17, 1, "expected 'Frames:'"},
      {"NegativeFrames", Replace(kValid, "Frames: 2", "Frames: -3"), 17, 9,
       "needs a whole number of at least 1, found '-3'"},
      {"AbsurdFrameCount", Replace(kValid, "Frames: 2", "Frames: 99999999999999999999"), 17, 9,
       "is over the limit"},
      {"FramesTheFileCannotHold", Replace(kValid, "Frames: 2", "Frames: 5000000"), 17, 0,
       "'Frames: 5000000' with 9 channels needs at least"},
      {"MissingFrameTime", Replace(kValid, "Frame Time: 0.5\n", ""), 18, 1,
       "expected 'Frame Time:'"},
      {"ZeroFrameTime", Replace(kValid, "Frame Time: 0.5", "Frame Time: 0"), 18, 13,
       "must be between 1e-06 and 3600 s"},
      // found by the fuzzer: 1 / 1e-320 is an infinite frame rate
      {"DenormalFrameTime", Replace(kValid, "Frame Time: 0.5", "Frame Time: 1e-320"), 18, 13,
       "must be between 1e-06 and 3600 s, found 1e-320"},
      {"TooFewValues", Replace(kValid, "1 2 3 90 0 0 0 0 0", "1 2 3 90 0 0 0 0"), 20, 17,
       "frame line has 8 values, but the hierarchy's channels need 9"},
      {"TooManyValues", Replace(kValid, "1 2 3 0 0 0 0 0 0", "1 2 3 0 0 0 0 0 0 7"), 19, 19,
       "more than the 9 values"},
      {"NonNumericValue", Replace(kValid, "1 2 3 90", "1 2 x3 90"), 20, 5,
       "expected a number, found 'x3'"},
      {"NaNValue", Replace(kValid, "1 2 3 90", "1 2 nan 90"), 20, 5,
       "value 'nan' is not a finite number"},
      {"InfiniteValue", Replace(kValid, "1 2 3 90", "1 2 1e999 90"), 20, 5,
       "value '1e999' is not a finite number"},
      {"CommaDecimal", Replace(kValid, "1 2 3 90", "1 2 3,5 90"), 20, 5,
       "expected a number, found '3,5'"},
      // long numbers, so the file could hold the frames it claims and the count is what fails
      {"FewerFrameLines",
       Replace(Replace(kValid, "1 2 3 90 0 0 0 0 0\n", "\n\n"), "1 2 3 0 0 0 0 0 0",
               "1.000000 2.000000 3.000000 0.000000 0.000000 0.000000 0.000000 0.000000 0"),
       22, 1, "file ends after 1 frame lines, but 'Frames:' (line 17) says 2"},
      {"SecondEndSite",
       Replace(kValid, "    }\n  }", "    }\n    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }"),
       15, 5, "joint 'Spine' has a second End Site"},
      {"TooManyRotationChannels",
       Replace(kValid, "CHANNELS 3 Zrotation Xrotation Yrotation",
               "CHANNELS 4 Zrotation Xrotation Yrotation Zrotation"),
       9, 46, "more than 3 rotation channels"},
      {"SecondRoot",
       Replace(kValid, "MOTION", "ROOT Other\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\nMOTION"), 16, 1,
       "a second ROOT is not supported"},
      {"NulByte", Replace(kValid, "1 2 3 90", std::string("1 2 \0 90", 8)), 20, 0, "NUL byte"},
      {"TextAfterFrameTime", Replace(kValid, "Frame Time: 0.5", "Frame Time: 0.5 fps"), 18, 17,
       "unexpected text after the frame time"},
  };
}

class BvhMalformedTest : public ::testing::TestWithParam<Case> {};

TEST_P(BvhMalformedTest, ErrorNamesLineAndReason) {
  const Case& c = GetParam();
  auto clip = ParseBvh(c.text, "bad.bvh", BvhReadOptions{.scale = 1.0});
  ASSERT_FALSE(clip.ok()) << c.name << " parsed";
  const Error& e = clip.error();
  EXPECT_EQ(e.what, "cannot read BVH");
  EXPECT_EQ(e.line, c.line) << e.message();
  if (c.column) {
    EXPECT_EQ(e.column, c.column) << e.message();
  }
  EXPECT_NE(e.why.find(c.reason), std::string::npos) << e.message();
  EXPECT_EQ(e.where.rfind("bad.bvh:", 0), 0u) << e.message();
}

INSTANTIATE_TEST_SUITE_P(AllCases, BvhMalformedTest, ::testing::ValuesIn(Cases()),
                         [](const auto& info) { return info.param.name; });

TEST(BvhMalformedLimitsTest, FileSizeLimit) {
  auto clip = ParseBvh(kValid, "big.bvh", BvhReadOptions{.max_file_bytes = 100});
  ASSERT_FALSE(clip.ok());
  EXPECT_NE(clip.error().why.find("over the limit of 100 bytes"), std::string::npos);
}

TEST(BvhMalformedLimitsTest, JointLimit) {
  auto clip = ParseBvh(kValid, "j.bvh", BvhReadOptions{.max_joints = 1});
  ASSERT_FALSE(clip.ok());
  EXPECT_EQ(clip.error().line, 6);
  EXPECT_NE(clip.error().why.find("more than 1 joints"), std::string::npos);
}

TEST(BvhMalformedLimitsTest, BadScaleOption) {
  auto clip = ParseBvh(kValid, "s.bvh", BvhReadOptions{.scale = -1.0});
  ASSERT_FALSE(clip.ok());
  EXPECT_NE(clip.error().why.find("scale must be a positive"), std::string::npos);
}

TEST(BvhMalformedLimitsTest, MissingFileNamesPath) {
  auto clip = ReadBvh("/nonexistent/dir/walk.bvh");
  ASSERT_FALSE(clip.ok());
  EXPECT_EQ(clip.error().where, "/nonexistent/dir/walk.bvh");
  EXPECT_EQ(clip.error().why, "no such file");
}

}  // namespace
}  // namespace tandem::io
