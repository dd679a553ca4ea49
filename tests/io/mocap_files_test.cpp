// Every shared capture file parses, agrees with an independent count of its numbers, and
// survives write -> read.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "mocap_data.h"
#include "tandem/io/bvh.h"
#include "tandem/io/file.h"

namespace tandem::io {
namespace {

// An independent reading of the file's shape, with nothing shared with the reader: the
// channel count is the sum of the numbers after each CHANNELS keyword, the frame count the
// number of non-blank lines after the "Frame Time" line, and every such line is checked to have
// that many strtod-parsable tokens.
struct IndependentCount {
  long channels = 0;
  long declared_frames = -1;
  long frame_lines = 0;
  long bad_lines = 0;
};

IndependentCount CountByHand(const std::string& text) {
  IndependentCount c;
  std::istringstream in(text);
  std::string line;
  bool in_motion = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string w;
    if (!in_motion) {
      std::vector<std::string> tokens;
      while (words >> w) tokens.push_back(w);
      for (std::size_t i = 0; i + 1 < tokens.size(); ++i) {
        if (tokens[i] == "CHANNELS") c.channels += std::atol(tokens[i + 1].c_str());
        if (tokens[i] == "Frames:") c.declared_frames = std::atol(tokens[i + 1].c_str());
      }
      if (!tokens.empty() && tokens[0] == "Frame" && line.find("Time") != std::string::npos) {
        in_motion = true;
      }
      continue;
    }
    long values = 0;
    while (words >> w) {
      char* end = nullptr;
      std::strtod(w.c_str(), &end);
      if (*end != '\0') ++c.bad_lines;
      ++values;
    }
    if (values == 0) continue;
    ++c.frame_lines;
    if (values != c.channels) ++c.bad_lines;
  }
  return c;
}

class MocapFileTest : public ::testing::TestWithParam<std::filesystem::path> {};

TEST_P(MocapFileTest, ParsesAndMatchesIndependentCount) {
  const auto& path = GetParam();
  auto bytes = ReadFile(path, std::size_t{1} << 30);
  ASSERT_TRUE(bytes.ok()) << bytes.error().message();
  const IndependentCount expected = CountByHand(*bytes);
  auto clip = ReadBvh(path);
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  const anim::Motion& m = clip->motion;
  EXPECT_EQ(expected.bad_lines, 0);
  EXPECT_EQ(m.skeleton.num_channels(), expected.channels);
  EXPECT_EQ(m.num_frames, expected.declared_frames);
  EXPECT_EQ(m.num_frames, expected.frame_lines);
  EXPECT_TRUE(m.skeleton.Validate());
  EXPECT_GT(m.frame_rate, 1.0);
  // every capture here is a person: the detected unit makes it person-sized
  const double height = clip->info.rest_height_file_units * clip->info.scale;
  if (path.filename().string().rfind("parser_pybvh", 0) != 0) {
    EXPECT_GT(height, 1.0) << LengthUnitName(clip->info.unit);
    EXPECT_LT(height, 2.2) << LengthUnitName(clip->info.unit);
  }
}

TEST_P(MocapFileTest, WriteReadIsIdentity) {
  auto clip = ReadBvh(GetParam());
  ASSERT_TRUE(clip.ok()) << clip.error().message();
  const anim::Motion& m = clip->motion;
  auto text = FormatBvh(m, BvhWriteOptions{.scale = clip->info.scale});
  ASSERT_TRUE(text.ok()) << text.error().message();
  auto back = ParseBvh(*text, "roundtrip.bvh", BvhReadOptions{.scale = clip->info.scale});
  ASSERT_TRUE(back.ok()) << back.error().message();
  const anim::Motion& r = back->motion;
  ASSERT_EQ(r.num_frames, m.num_frames);
  EXPECT_EQ(r.skeleton.names, m.skeleton.names);
  EXPECT_EQ(r.skeleton.parents, m.skeleton.parents);
  EXPECT_EQ(r.skeleton.channels, m.skeleton.channels);
  EXPECT_NEAR(r.frame_rate, m.frame_rate, 1e-6 * m.frame_rate);
  double max_angle = 0, max_distance = 0;
  for (std::size_t i = 0; i < m.rotations.size(); ++i) {
    max_angle = std::max(max_angle, QuatAngularDistance(m.rotations[i], r.rotations[i]));
    max_distance = std::max(max_distance, (m.translations[i] - r.translations[i]).norm());
  }
  EXPECT_LT(max_angle, 1e-6);
  EXPECT_LT(max_distance, 1e-6);
  for (int j = 0; j < m.num_joints(); ++j) {
    EXPECT_LT((m.skeleton.rest_offsets[j] - r.skeleton.rest_offsets[j]).norm(), 1e-6);
  }
}

std::string TestName(const ::testing::TestParamInfo<std::filesystem::path>& info) {
  std::string name = info.param.stem().string();
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(SharedCaptures, MocapFileTest,
                         ::testing::ValuesIn(tandem::testing::MocapFiles()), TestName);

TEST(MocapFolderTest, HasTheSharedFiles) { EXPECT_GE(tandem::testing::MocapFiles().size(), 40u); }

}  // namespace
}  // namespace tandem::io
