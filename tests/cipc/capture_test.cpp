#include "tandem/cipc/capture.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "mocap_data.h"
#include "tandem/io/bvh.h"

namespace tandem::cipc {
namespace {

anim::Motion Read(const std::string& file) {
  auto clip = io::ReadBvh(testing::MocapDir() / file);
  EXPECT_TRUE(clip.ok()) << clip.error().message();
  return clip.ok() ? std::move(clip->motion) : anim::Motion{};
}

TEST(PairCapture, SalsaPairComsShareOneWorldFrame) {
  const anim::Motion a = Read("cmu_60_10_salsa_take10_personA_scaled.bvh");
  const anim::Motion b = Read("cmu_61_10_salsa_take10_personB_scaled.bvh");
  auto pair = ExtractPairCapture(a, "A", b, "B");
  ASSERT_TRUE(pair.ok()) << pair.error().message();
  EXPECT_EQ(pair->num_frames, 1197);
  EXPECT_NEAR(pair->frame_rate, 120.0, 0.01);
  double min_d = 1e9, max_d = 0;
  for (int f = 0; f < pair->num_frames; ++f) {
    const double d = (pair->com[0][f] - pair->com[1][f]).norm();
    min_d = std::min(min_d, d);
    max_d = std::max(max_d, d);
  }
  // SOURCES.md: the partners' roots stay 0.26-1.9 m apart; COMs are close to the roots
  EXPECT_GT(min_d, 0.15);
  EXPECT_LT(max_d, 2.1);
  for (int c = 0; c < 2; ++c) {
    EXPECT_GT(pair->mean_com_height[c], 0.6);
    EXPECT_LT(pair->mean_com_height[c], 1.1);
  }
}

TEST(PairCapture, RefusesTakesOfDifferentLengths) {
  const anim::Motion a = Read("cmu_60_10_salsa_take10_personA_scaled.bvh");
  const anim::Motion b = Read("cmu_61_05_salsa_take05_personB_scaled.bvh");
  auto pair = ExtractPairCapture(a, "a.bvh", b, "b.bvh");
  ASSERT_FALSE(pair.ok());
  EXPECT_EQ(pair.error().where, "a.bvh and b.bvh");
  EXPECT_NE(pair.error().why.find("lengths differ (1197 and 1678 frames)"), std::string::npos)
      << pair.error().message();
}

TEST(PairCapture, RefusesTakesOfDifferentFrameRates) {
  const anim::Motion a = Read("cmu_60_10_salsa_take10_personA_scaled.bvh");
  anim::Motion b = Read("cmu_61_10_salsa_take10_personB_scaled.bvh");
  b.frame_rate = 60.0;
  auto pair = ExtractPairCapture(a, "a.bvh", b, "b.bvh");
  ASSERT_FALSE(pair.ok());
  EXPECT_NE(pair.error().why.find("frame rates differ (120.005 Hz and 60 Hz)"), std::string::npos)
      << pair.error().message();
}

TEST(PairCapture, RefusesSkeletonWithoutLimbsNamingTheTake) {
  // a hand-written 4-joint fixture: no arms or legs for the segment model
  anim::Motion a = Read("parser_pybvh_rotation_first_root.bvh");
  anim::Motion b = a;
  auto pair = ExtractPairCapture(a, "first.bvh", b, "second.bvh");
  ASSERT_FALSE(pair.ok());
  EXPECT_EQ(pair.error().where, "first.bvh");
  EXPECT_NE(pair.error().why.find("cannot build the body model"), std::string::npos)
      << pair.error().message();
}

}  // namespace
}  // namespace tandem::cipc
