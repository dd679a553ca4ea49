// write -> read is the identity: rotations within 1e-6 rad, translations within 1e-6 m.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <sstream>

#include "authored.h"
#include "tandem/io/bvh.h"

namespace tandem::io {
namespace {

using anim::Channel;

// Largest rotation [rad] and translation [m] difference between two motions of one skeleton.
struct Difference {
  double rotation = 0;
  double translation = 0;
};
Difference Compare(const anim::Motion& a, const anim::Motion& b) {
  Difference d;
  for (std::size_t i = 0; i < a.rotations.size(); ++i) {
    d.rotation = std::max(d.rotation, QuatAngularDistance(a.rotations[i], b.rotations[i]));
    d.translation = std::max(d.translation, (a.translations[i] - b.translations[i]).norm());
  }
  return d;
}

void ExpectSameSkeleton(const anim::Skeleton& a, const anim::Skeleton& b) {
  EXPECT_EQ(a.names, b.names);
  EXPECT_EQ(a.parents, b.parents);
  EXPECT_EQ(a.channels, b.channels);
  ASSERT_EQ(a.end_sites.size(), b.end_sites.size());
  for (int j = 0; j < a.num_joints(); ++j) {
    EXPECT_LT((a.rest_offsets[j] - b.rest_offsets[j]).norm(), 1e-6) << a.names[j];
    ASSERT_EQ(a.end_sites[j].has_value(), b.end_sites[j].has_value()) << a.names[j];
    if (a.end_sites[j]) {
      EXPECT_LT((*a.end_sites[j] - *b.end_sites[j]).norm(), 1e-6);
    }
  }
}

// Random rotations on every joint, for each rotation order, including gimbal-lock angles.
TEST(BvhRoundTripTest, RandomRotationsInEveryChannelOrder) {
  const std::vector<std::vector<Channel>> orders = {
      {Channel::kXrotation, Channel::kYrotation, Channel::kZrotation},
      {Channel::kXrotation, Channel::kZrotation, Channel::kYrotation},
      {Channel::kYrotation, Channel::kXrotation, Channel::kZrotation},
      {Channel::kYrotation, Channel::kZrotation, Channel::kXrotation},
      {Channel::kZrotation, Channel::kXrotation, Channel::kYrotation},
      {Channel::kZrotation, Channel::kYrotation, Channel::kXrotation},
      {Channel::kZrotation, Channel::kXrotation, Channel::kZrotation},  // proper Euler
  };
  anim::Skeleton s;
  for (std::size_t k = 0; k < orders.size(); ++k) {
    // not "j" + ...: GCC 12's -Wrestrict misfires on it (PR 105329)
    s.names.push_back(std::string("j").append(std::to_string(k)));
    s.parents.push_back(static_cast<int>(k) - 1);
    s.rest_offsets.push_back(Vec3(0.1, 0.2, 0.3) * k);
    std::vector<Channel> ch = orders[k];
    if (k == 0)
      ch.insert(ch.begin(), {Channel::kXposition, Channel::kYposition, Channel::kZposition});
    s.channels.push_back(ch);
    s.end_sites.push_back(k + 1 == orders.size() ? std::optional<Vec3>(Vec3(0, 0, 0.1))
                                                 : std::nullopt);
  }
  ASSERT_TRUE(s.Validate());
  anim::Motion m = anim::MakeRestMotion(s, 120.0, 200);
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int f = 0; f < m.num_frames; ++f) {
    for (int j = 0; j < s.num_joints(); ++j) {
      Quat q(n(rng), n(rng), n(rng), n(rng));
      // some frames exactly at gimbal lock of the Tait-Bryan orders
      if (f % 17 == 0) q = AxisRotation(1, kPi / 2) * AxisRotation(0, 0.3);
      m.rotation_frames()(f, j) = q.normalized();
    }
    m.translation_frames()(f, 0) = Vec3(n(rng), n(rng), n(rng));
  }
  for (double scale : {1.0, 0.01, 0.0254}) {
    auto text = FormatBvh(m, BvhWriteOptions{.scale = scale});
    ASSERT_TRUE(text.ok()) << text.error().message();
    auto back = ParseBvh(*text, "rt.bvh", BvhReadOptions{.scale = scale});
    ASSERT_TRUE(back.ok()) << back.error().message();
    ExpectSameSkeleton(m.skeleton, back->motion.skeleton);
    const Difference d = Compare(m, back->motion);
    EXPECT_LT(d.rotation, 1e-6) << "scale " << scale;
    EXPECT_LT(d.translation, 1e-6) << "scale " << scale;
  }
}

TEST(BvhRoundTripTest, EulerAnglesStayContinuous) {
  // a steady spin about file Y through several turns must not jump by 360 degrees
  anim::Skeleton s = testing::ChainSkeleton();
  anim::Motion m = anim::MakeRestMotion(s, 30.0, 120);
  for (int f = 0; f < m.num_frames; ++f) {
    m.rotation_frames()(f, 0) = AxisRotation(2, 0.2 * f);  // world Z = file Y
  }
  auto text = FormatBvh(m);
  ASSERT_TRUE(text.ok());
  auto back = ParseBvh(*text, "spin.bvh", BvhReadOptions{.scale = 1.0});
  ASSERT_TRUE(back.ok());
  // read the root's Yrotation column back: it should grow by 0.2 rad every frame
  const std::string& t = *text;
  std::size_t pos = t.find("Frame Time:");
  pos = t.find('\n', pos) + 1;
  double previous = 0;
  for (int f = 0; f < m.num_frames; ++f) {
    const std::size_t end = t.find('\n', pos);
    std::istringstream line(t.substr(pos, end - pos));
    double v[6];
    for (double& x : v) line >> x;
    if (f > 0) {
      EXPECT_NEAR(v[5] - previous, 0.2 * 180 / kPi, 1e-4) << "frame " << f;
    }
    previous = v[5];
    pos = end + 1;
  }
}

TEST(BvhRoundTripTest, WriteIsAtomicAndReadable) {
  const auto dir = std::filesystem::temp_directory_path() / "tandem_bvh_rt";
  std::filesystem::create_directories(dir);
  const auto path = dir / "chain.bvh";
  anim::Motion m = anim::MakeRestMotion(testing::ChainSkeleton(), 24.0, 5);
  m.rotation_frames()(3, 2) = AxisRotation(0, 0.7);
  ASSERT_TRUE(WriteBvh(m, path).ok());
  // no temporary file is left beside it
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  auto back = ReadBvh(path, BvhReadOptions{.scale = 1.0});
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_LT(Compare(m, back->motion).rotation, 1e-6);
  EXPECT_NEAR(back->motion.frame_rate, 24.0, 1e-6);
  std::filesystem::remove_all(dir);
}

TEST(BvhRoundTripTest, WriteToMissingDirectoryFails) {
  anim::Motion m = anim::MakeRestMotion(testing::ChainSkeleton(), 24.0, 2);
  const Status s = WriteBvh(m, "/nonexistent/dir/out.bvh");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().where, "/nonexistent/dir/out.bvh");
}

TEST(BvhRoundTripTest, JointWithoutRotationChannelsKeepsRestRotation) {
  anim::Skeleton s = testing::ChainSkeleton();
  s.channels[2] = {};
  anim::Motion m = anim::MakeRestMotion(s, 10.0, 2);
  m.rotation_frames()(1, 1) = AxisRotation(1, 0.5);
  auto text = FormatBvh(m);
  ASSERT_TRUE(text.ok());
  auto back = ParseBvh(*text, "x.bvh", BvhReadOptions{.scale = 1.0});
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_LT(Compare(m, back->motion).rotation, 1e-6);
}

}  // namespace
}  // namespace tandem::io
