// glTF export: written with tinygltf, read back with tinygltf, and the animation evaluated here
// (LINEAR: lerp and a slerp that does not flip signs, as a component-wise importer would) and
// compared with the source motion, turned to Y up independently of the exporter's formulas.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <tiny_gltf.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mocap_data.h"
#include "tandem/anim/kinematics.h"
#include "tandem/anim/sampling.h"
#include "tandem/io/bvh.h"
#include "tandem/io/gltf.h"

namespace tandem::io {
namespace {

namespace fs = std::filesystem;
using anim::Channel;

// Z up to Y up as a change of frame: C^-1 with C the +90 degree turn about X.
Quat WorldToYUp() { return Quat(Eigen::AngleAxisd(-kPi / 2, Vec3::UnitX())); }
Vec3 ToYUp(const Vec3& p) { return WorldToYUp() * p; }
Quat ToYUp(const Quat& q) { return WorldToYUp() * q * WorldToYUp().conjugate(); }

// Five joints, two End Sites, a position-animated spine and sign flips in the source
// quaternions (q and -q on alternate frames), which the export must make continuous.
anim::Motion AuthoredMotion() {
  anim::Skeleton sk;
  const std::vector<Channel> rotation_channels = {Channel::kZrotation, Channel::kXrotation,
                                                  Channel::kYrotation};
  // spelled out rather than inserted: GCC 12's -Warray-bounds misfires on the insert (PR 107852)
  const std::vector<Channel> all_channels = {Channel::kXposition, Channel::kYposition,
                                             Channel::kZposition, Channel::kZrotation,
                                             Channel::kXrotation, Channel::kYrotation};
  auto add = [&](std::string name, int parent, Vec3 offset, bool positions,
                 std::optional<Vec3> end_site) {
    sk.names.push_back(std::move(name));
    sk.parents.push_back(parent);
    sk.rest_offsets.push_back(offset);
    sk.channels.push_back(positions ? all_channels : rotation_channels);
    sk.end_sites.push_back(end_site);
  };
  add("Hips", -1, Vec3(0.0, 0.0, 0.95), true, std::nullopt);
  add("Spine", 0, Vec3(0.0, 0.02, 0.25), true, std::nullopt);
  add("Head", 1, Vec3(0.0, 0.0, 0.35), false, Vec3(0.0, 0.0, 0.2));
  add("LeftHip", 0, Vec3(0.1, 0.0, -0.05), false, std::nullopt);
  add("LeftKnee", 3, Vec3(0.0, 0.0, -0.45), false, Vec3(0.0, 0.05, -0.42));
  EXPECT_TRUE(sk.Validate());

  anim::Motion motion = anim::MakeRestMotion(sk, 30.0, 8);
  auto tr = motion.translation_frames();
  auto rot = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    tr(f, 0) = Vec3(0.1 * f, -0.05 * f, 0.95 + 0.01 * f);
    tr(f, 1) = sk.rest_offsets[1] + Vec3(0.0, 0.0, 0.005 * f);
    rot(f, 0) = AxisRotation(2, 0.3 * f) * AxisRotation(0, 0.05 * f);
    rot(f, 1) = AxisRotation(1, 0.1 * std::sin(f));
    rot(f, 2) = AxisRotation(0, 0.2 * f - 0.5);
    rot(f, 3) = AxisRotation(0, -0.4 + 0.15 * f);
    if (f % 2 == 1) rot(f, 3).coeffs() = -rot(f, 3).coeffs();
    rot(f, 4) = AxisRotation(0, 0.1 * f) * AxisRotation(2, 0.3);
  }
  return motion;
}

class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            fmt::format("tandem_gltf_{}_{}_{}", ::getpid(), info->test_suite_name(), info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::optional<tinygltf::Model> LoadGlb(const fs::path& path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = loader.LoadBinaryFromFile(&model, &err, &warn, path.string());
  EXPECT_TRUE(ok) << err;
  EXPECT_EQ(warn, "");
  if (!ok) return std::nullopt;
  return model;
}

int NumComponents(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
      return 4;
    case TINYGLTF_TYPE_MAT4:
      return 16;
    default:
      return 0;
  }
}

// The floats of an accessor, checking it lies within its view and buffer.
std::vector<float> ReadFloats(const tinygltf::Model& model, int accessor_index) {
  const tinygltf::Accessor& a = model.accessors.at(accessor_index);
  EXPECT_EQ(a.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  const int nc = NumComponents(a.type);
  EXPECT_GT(nc, 0);
  const tinygltf::BufferView& view = model.bufferViews.at(a.bufferView);
  const tinygltf::Buffer& buffer = model.buffers.at(view.buffer);
  const std::size_t element = nc * sizeof(float);
  const std::size_t stride = view.byteStride ? view.byteStride : element;
  EXPECT_EQ(view.byteOffset % 4, 0u);
  EXPECT_EQ(a.byteOffset % 4, 0u);
  EXPECT_LE(a.byteOffset + stride * (a.count - 1) + element, view.byteLength);
  EXPECT_LE(view.byteOffset + view.byteLength, buffer.data.size());
  std::vector<float> out(a.count * nc);
  for (std::size_t i = 0; i < a.count; ++i) {
    std::memcpy(&out[i * nc], buffer.data.data() + view.byteOffset + a.byteOffset + i * stride,
                element);
  }
  return out;
}

// One animation read back: keyframe times and per-node tracks.
struct Track {
  std::vector<float> times;
  std::vector<float> values;  // (count x 3) or (count x 4, xyzw)
};
struct Clip {
  std::vector<Transform> rest;        // (nnodes) node transforms without animation
  std::vector<int> parents;           // (nnodes) from the children lists, -1 for roots
  std::map<int, Track> translations;  // node -> track
  std::map<int, Track> rotations;     // node -> track
};

Clip ReadClip(const tinygltf::Model& model) {
  Clip clip;
  const std::size_t nn = model.nodes.size();
  clip.rest.resize(nn);
  clip.parents.assign(nn, -1);
  for (std::size_t i = 0; i < nn; ++i) {
    const tinygltf::Node& node = model.nodes[i];
    EXPECT_TRUE(node.matrix.empty());
    EXPECT_TRUE(node.scale.empty());
    if (!node.translation.empty()) {
      clip.rest[i].translation =
          Vec3(node.translation[0], node.translation[1], node.translation[2]);
    }
    if (!node.rotation.empty()) {
      clip.rest[i].rotation =
          Quat(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
    }
    for (int c : node.children) {
      EXPECT_EQ(clip.parents.at(c), -1) << "node " << c << " has two parents";
      clip.parents.at(c) = static_cast<int>(i);
    }
  }
  EXPECT_EQ(model.animations.size(), 1u);
  if (model.animations.empty()) return clip;
  const tinygltf::Animation& animation = model.animations[0];
  for (const tinygltf::AnimationChannel& channel : animation.channels) {
    const tinygltf::AnimationSampler& sampler = animation.samplers.at(channel.sampler);
    EXPECT_EQ(sampler.interpolation, "LINEAR");
    const tinygltf::Accessor& input = model.accessors.at(sampler.input);
    EXPECT_EQ(input.type, TINYGLTF_TYPE_SCALAR);
    Track track{ReadFloats(model, sampler.input), ReadFloats(model, sampler.output)};
    // glTF requires min/max on sampler inputs
    EXPECT_EQ(input.minValues.size(), 1u);
    EXPECT_EQ(input.maxValues.size(), 1u);
    if (input.minValues.size() == 1 && input.maxValues.size() == 1 && !track.times.empty()) {
      EXPECT_EQ(input.minValues[0], double(track.times.front()));
      EXPECT_EQ(input.maxValues[0], double(track.times.back()));
    }
    EXPECT_TRUE(std::is_sorted(track.times.begin(), track.times.end()));
    EXPECT_EQ(std::adjacent_find(track.times.begin(), track.times.end()), track.times.end());
    if (channel.target_path == "translation") {
      EXPECT_EQ(model.accessors.at(sampler.output).type, TINYGLTF_TYPE_VEC3);
      EXPECT_EQ(track.values.size(), 3 * track.times.size());
      EXPECT_TRUE(clip.translations.emplace(channel.target_node, track).second);
    } else if (channel.target_path == "rotation") {
      EXPECT_EQ(model.accessors.at(sampler.output).type, TINYGLTF_TYPE_VEC4);
      EXPECT_EQ(track.values.size(), 4 * track.times.size());
      EXPECT_TRUE(clip.rotations.emplace(channel.target_node, track).second);
    } else {
      ADD_FAILURE() << "unexpected channel path " << channel.target_path;
    }
  }
  return clip;
}

// Keyframe k and weight w with times[k] <= t < times[k+1], clamped to the ends.
std::pair<std::size_t, double> Locate(const std::vector<float>& times, double t) {
  if (t <= times.front() || times.size() == 1) return {0, 0.0};
  if (t >= times.back()) return {times.size() - 1, 0.0};
  const auto upper = std::upper_bound(times.begin(), times.end(), t,
                                      [](double value, float key) { return value < key; });
  const std::size_t k = std::distance(times.begin(), upper) - 1;
  return {k, (t - times[k]) / (double(times[k + 1]) - times[k])};
}

Vec3 VecAt(const Track& track, std::size_t k) {
  return Vec3(track.values[3 * k], track.values[3 * k + 1], track.values[3 * k + 2]);
}
Quat QuatAt(const Track& track, std::size_t k) {
  return Quat(track.values[4 * k + 3], track.values[4 * k], track.values[4 * k + 1],
              track.values[4 * k + 2]);
}

// Slerp along the arc between the two quaternions as stored: it takes the long way if their
// dot product is negative, as component-wise interpolation does.
Quat SlerpAsStored(const Quat& a, const Quat& b, double w) {
  const double d = std::clamp(a.dot(b), -1.0, 1.0);
  const double theta = std::acos(d);
  Eigen::Vector4d c;
  if (std::sin(theta) < 1e-9) {
    c = (1 - w) * a.coeffs() + w * b.coeffs();
  } else {
    c = (std::sin((1 - w) * theta) * a.coeffs() + std::sin(w * theta) * b.coeffs()) /
        std::sin(theta);
  }
  Quat q;
  q.coeffs() = c.normalized();
  return q;
}

// Local node transforms at time t [s].
std::vector<Transform> SampleClip(const Clip& clip, double t) {
  std::vector<Transform> local = clip.rest;
  for (const auto& [node, track] : clip.translations) {
    const auto [k, w] = Locate(track.times, t);
    local[node].translation =
        w == 0.0 ? VecAt(track, k) : Vec3((1 - w) * VecAt(track, k) + w * VecAt(track, k + 1));
  }
  for (const auto& [node, track] : clip.rotations) {
    const auto [k, w] = Locate(track.times, t);
    local[node].rotation =
        w == 0.0 ? QuatAt(track, k) : SlerpAsStored(QuatAt(track, k), QuatAt(track, k + 1), w);
  }
  return local;
}

// World transforms of nodes, parents resolved recursively (no order assumed).
std::vector<Transform> NodeWorld(const Clip& clip, const std::vector<Transform>& local) {
  std::vector<std::optional<Transform>> world(local.size());
  auto resolve = [&](auto&& self, int i) -> Transform {
    if (!world[i]) {
      world[i] = clip.parents[i] < 0 ? local[i] : self(self, clip.parents[i]) * local[i];
    }
    return *world[i];
  };
  std::vector<Transform> out;
  for (std::size_t i = 0; i < local.size(); ++i) out.push_back(resolve(resolve, int(i)));
  return out;
}

std::vector<float> TimesOf(const Clip& clip) {
  return clip.rotations.empty() ? std::vector<float>{} : clip.rotations.begin()->second.times;
}

// Largest joint and End Site position error [m] between the source (in Y up) and the file, at
// the given times.
double MaxWorldPositionError(const anim::Motion& motion, const Clip& clip,
                             const std::vector<double>& times) {
  const anim::Skeleton& sk = motion.skeleton;
  double max_error = 0.0;
  for (double t : times) {
    const std::vector<Transform> source =
        anim::ForwardKinematics(sk, anim::SampleMotion(motion, t));
    const std::vector<Vec3> source_tips = anim::EndSitePositions(sk, source);
    const std::vector<Transform> file = NodeWorld(clip, SampleClip(clip, t));
    EXPECT_EQ(file.size(), source.size() + source_tips.size());
    if (file.size() != source.size() + source_tips.size())
      return std::numeric_limits<double>::infinity();
    for (int j = 0; j < sk.num_joints(); ++j) {
      max_error = std::max(max_error, (ToYUp(source[j].translation) - file[j].translation).norm());
    }
    for (std::size_t e = 0; e < source_tips.size(); ++e) {
      max_error = std::max(max_error,
                           (ToYUp(source_tips[e]) - file[sk.num_joints() + e].translation).norm());
    }
  }
  return max_error;
}

TEST(GltfExport, AuthoredMotionRoundTrips) {
  const anim::Motion motion = AuthoredMotion();
  const anim::Skeleton& sk = motion.skeleton;
  TempDir dir;
  const fs::path path = dir.path() / "authored.glb";
  const Status written = WriteGlb(motion, path, {.animation_name = "authored_clip"});
  ASSERT_TRUE(written.ok()) << written.error().message();
  std::optional<tinygltf::Model> model = LoadGlb(path);
  ASSERT_TRUE(model);

  // nodes: the joints in order, then "<joint>_end" for Head and LeftKnee
  ASSERT_EQ(model->nodes.size(), 7u);
  for (int j = 0; j < sk.num_joints(); ++j) EXPECT_EQ(model->nodes[j].name, sk.names[j]);
  EXPECT_EQ(model->nodes[5].name, "Head_end");
  EXPECT_EQ(model->nodes[6].name, "LeftKnee_end");
  EXPECT_EQ(model->nodes[0].children, (std::vector<int>{1, 3}));
  EXPECT_EQ(model->nodes[1].children, (std::vector<int>{2}));
  EXPECT_EQ(model->nodes[2].children, (std::vector<int>{5}));
  EXPECT_EQ(model->nodes[3].children, (std::vector<int>{4}));
  EXPECT_EQ(model->nodes[4].children, (std::vector<int>{6}));
  EXPECT_TRUE(model->nodes[5].children.empty());
  ASSERT_EQ(model->scenes.size(), 1u);
  EXPECT_EQ(model->defaultScene, 0);
  EXPECT_EQ(model->scenes[0].nodes, (std::vector<int>{0}));
  EXPECT_EQ(model->asset.version, "2.0");
  EXPECT_TRUE(model->meshes.empty());

  // rest pose: offsets turned to Y up, identity rotations
  const Clip clip = ReadClip(*model);
  for (int j = 0; j < sk.num_joints(); ++j) {
    EXPECT_LT((clip.rest[j].translation - ToYUp(sk.rest_offsets[j])).norm(), 1e-12) << j;
    EXPECT_TRUE(clip.rest[j].rotation.isApprox(Quat::Identity())) << j;
  }
  EXPECT_LT((clip.rest[6].translation - ToYUp(*sk.end_sites[4])).norm(), 1e-12);

  // the skin: every joint (then the End Sites), inverse bind matrices undo the rest world
  ASSERT_EQ(model->skins.size(), 1u);
  const tinygltf::Skin& skin = model->skins[0];
  EXPECT_EQ(skin.joints, (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(skin.skeleton, 0);
  ASSERT_GE(skin.inverseBindMatrices, 0);
  EXPECT_EQ(model->accessors[skin.inverseBindMatrices].type, TINYGLTF_TYPE_MAT4);
  const std::vector<float> ibm = ReadFloats(*model, skin.inverseBindMatrices);
  ASSERT_EQ(ibm.size(), 16 * skin.joints.size());
  const std::vector<Transform> rest_world = NodeWorld(clip, clip.rest);
  for (std::size_t i = 0; i < skin.joints.size(); ++i) {
    const Eigen::Matrix4f m(ibm.data() + 16 * i);  // column-major, as glTF stores it
    const Mat4 product = m.cast<double>() * rest_world[skin.joints[i]].Matrix();
    EXPECT_LT((product - Mat4::Identity()).cwiseAbs().maxCoeff(), 1e-6) << i;
  }

  // channels: root and Spine translate, every joint rotates
  EXPECT_EQ(model->animations[0].name, "authored_clip");
  std::vector<int> translated, rotated;
  for (const auto& [node, track] : clip.translations) translated.push_back(node);
  for (const auto& [node, track] : clip.rotations) rotated.push_back(node);
  EXPECT_EQ(translated, (std::vector<int>{0, 1}));
  EXPECT_EQ(rotated, (std::vector<int>{0, 1, 2, 3, 4}));

  // keyframes are unit and sign-continuous, although LeftHip's source flips every frame
  for (const auto& [node, track] : clip.rotations) {
    ASSERT_EQ(track.times.size(), std::size_t(motion.num_frames));
    for (std::size_t k = 0; k < track.times.size(); ++k) {
      EXPECT_NEAR(QuatAt(track, k).norm(), 1.0, 1e-6);
      if (k > 0) {
        EXPECT_GE(QuatAt(track, k - 1).dot(QuatAt(track, k)), 0.0) << node << " " << k;
      }
    }
  }

  // sampled between and at frames, locals match the source turned to Y up
  double max_translation_error = 0.0, max_rotation_error = 0.0;
  for (int step = 0; step <= 4 * (motion.num_frames - 1); ++step) {
    const double t = step * 0.25 * motion.frame_time() + (step % 4 == 3 ? 0.003 : 0.0);
    const anim::Pose source = anim::SampleMotion(motion, t);
    const std::vector<Transform> local = SampleClip(clip, t);
    for (int j = 0; j < sk.num_joints(); ++j) {
      const double dt = (ToYUp(source.translations[j]) - local[j].translation).norm();
      const double dr = QuatAngularDistance(ToYUp(source.rotations[j]), local[j].rotation);
      EXPECT_LT(dt, 1e-5) << "t " << t << " joint " << sk.names[j];
      EXPECT_LT(dr, 1e-5) << "t " << t << " joint " << sk.names[j];
      max_translation_error = std::max(max_translation_error, dt);
      max_rotation_error = std::max(max_rotation_error, dr);
    }
  }
  RecordProperty("max_translation_error_m", fmt::format("{:.3g}", max_translation_error));
  RecordProperty("max_rotation_error_rad", fmt::format("{:.3g}", max_rotation_error));

  const std::vector<double> times = {0.0, 0.4 * motion.frame_time(), 3.7 * motion.frame_time(),
                                     motion.duration()};
  EXPECT_LT(MaxWorldPositionError(motion, clip, times), 1e-5);
}

TEST(GltfExport, KeyframeTimesAreTheFrameTimes) {
  const anim::Motion motion = AuthoredMotion();
  TempDir dir;
  ASSERT_TRUE(WriteGlb(motion, dir.path() / "a.glb").ok());
  std::optional<tinygltf::Model> model = LoadGlb(dir.path() / "a.glb");
  ASSERT_TRUE(model);
  EXPECT_EQ(model->animations.at(0).name, "motion");
  const std::vector<float> times = TimesOf(ReadClip(*model));
  ASSERT_EQ(times.size(), std::size_t(motion.num_frames));
  for (int f = 0; f < motion.num_frames; ++f) EXPECT_FLOAT_EQ(times[f], f / motion.frame_rate);
}

TEST(GltfExport, WithoutEndSites) {
  const anim::Motion motion = AuthoredMotion();
  TempDir dir;
  ASSERT_TRUE(WriteGlb(motion, dir.path() / "a.glb", {.include_end_sites = false}).ok());
  std::optional<tinygltf::Model> model = LoadGlb(dir.path() / "a.glb");
  ASSERT_TRUE(model);
  EXPECT_EQ(model->nodes.size(), 5u);
  EXPECT_EQ(model->skins.at(0).joints, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_TRUE(model->nodes[4].children.empty());
}

TEST(GltfExport, SingleFrameMotion) {
  anim::Motion motion = AuthoredMotion();
  motion.num_frames = 1;
  motion.translations.resize(motion.num_joints());
  motion.rotations.resize(motion.num_joints());
  TempDir dir;
  ASSERT_TRUE(WriteGlb(motion, dir.path() / "one.glb").ok());
  std::optional<tinygltf::Model> model = LoadGlb(dir.path() / "one.glb");
  ASSERT_TRUE(model);
  const Clip clip = ReadClip(*model);
  EXPECT_EQ(TimesOf(clip), (std::vector<float>{0.0f}));
  EXPECT_LT(MaxWorldPositionError(motion, clip, {0.0, 1.0}), 1e-5);
}

TEST(GltfExport, BytesAreDeterministicAndMatchTheFile) {
  const anim::Motion motion = AuthoredMotion();
  const Result<std::string> a = FormatGlb(motion);
  const Result<std::string> b = FormatGlb(motion);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
  EXPECT_EQ(a->substr(0, 4), "glTF");
  EXPECT_EQ(a->size() % 4, 0u);
  TempDir dir;
  ASSERT_TRUE(WriteGlb(motion, dir.path() / "a.glb").ok());
  std::ifstream in(dir.path() / "a.glb", std::ios::binary);
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(file, *a);
}

// A capture exported and read back: FK world positions of every joint and End Site agree.
void ExpectCaptureRoundTrips(std::string_view name_part) {
  const std::vector<fs::path> files = tandem::testing::MocapFiles();
  const auto it = std::find_if(files.begin(), files.end(), [&](const fs::path& p) {
    return p.filename().string().find(name_part) != std::string::npos;
  });
  ASSERT_NE(it, files.end()) << "no capture named like " << name_part;
  const Result<BvhClip> bvh = ReadBvh(*it);
  ASSERT_TRUE(bvh.ok()) << bvh.error().message();
  const anim::Motion& motion = bvh->motion;

  TempDir dir;
  const fs::path path = dir.path() / "capture.glb";
  const Status written = WriteGlb(motion, path);
  ASSERT_TRUE(written.ok()) << written.error().message();
  std::optional<tinygltf::Model> model = LoadGlb(path);
  ASSERT_TRUE(model);
  const Clip clip = ReadClip(*model);
  const int n = motion.num_joints();
  ASSERT_GE(model->nodes.size(), std::size_t(n));
  for (int j = 0; j < n; ++j) EXPECT_EQ(model->nodes[j].name, motion.skeleton.names[j]);
  EXPECT_EQ(clip.rotations.size(), std::size_t(n));
  EXPECT_EQ(model->skins.at(0).joints.size(), model->nodes.size());

  // a joint has a translation channel if it is the root or leaves its rest offset by more than
  // noise (the exporter's threshold is 1e-6 m; in between, either is right)
  const auto tr = motion.translation_frames();
  for (int j = 0; j < n; ++j) {
    double deviation = 0.0;
    for (int f = 0; f < motion.num_frames; ++f) {
      deviation = std::max(deviation, (tr(f, j) - motion.skeleton.rest_offsets[j]).norm());
    }
    const std::size_t channels = clip.translations.count(j);
    if (j == 0 || deviation > 1e-5) {
      EXPECT_EQ(channels, 1u) << motion.skeleton.names[j];
    }
    if (j > 0 && deviation < 1e-7) {
      EXPECT_EQ(channels, 0u) << motion.skeleton.names[j];
    }
  }

  // at keyframes (the stored times) and between them
  const std::vector<float> key_times = TimesOf(clip);
  ASSERT_EQ(key_times.size(), std::size_t(motion.num_frames));
  const int nf = motion.num_frames;
  std::vector<double> times;
  for (int f : {0, 1, nf / 4, nf / 2, nf - 1}) times.push_back(key_times[f]);
  for (double x : {10.5, nf / 3 + 0.25}) times.push_back(x * motion.frame_time());
  const double error = MaxWorldPositionError(motion, clip, times);
  EXPECT_LT(error, 1e-4);
  ::testing::Test::RecordProperty("joints", n);
  ::testing::Test::RecordProperty("translation_channels", int(clip.translations.size()));
  ::testing::Test::RecordProperty("bytes", int(fs::file_size(path)));
  ::testing::Test::RecordProperty("max_position_error_m", fmt::format("{:.3g}", error));
}

TEST(GltfExport, CmuCaptureRoundTrips) { ExpectCaptureRoundTrips("cmu_02_05"); }

TEST(GltfExport, BandaiCaptureRoundTrips) { ExpectCaptureRoundTrips("bandai1_kick"); }

TEST(GltfExport, MissingDirectoryIsAnErrorNamingThePath) {
  TempDir dir;
  const fs::path path = dir.path() / "no_such_dir" / "out.glb";
  const Status written = WriteGlb(AuthoredMotion(), path);
  ASSERT_FALSE(written.ok());
  EXPECT_EQ(written.error().what, "cannot write glTF");
  EXPECT_NE(written.error().where.find(path.string()), std::string::npos) << written.error().where;
  EXPECT_FALSE(written.error().why.empty());
  EXPECT_FALSE(fs::exists(path));
}

TEST(GltfExport, RejectsEmptyMotion) {
  anim::Motion motion = AuthoredMotion();
  motion.num_frames = 0;
  motion.translations.clear();
  motion.rotations.clear();
  TempDir dir;
  const Status written = WriteGlb(motion, dir.path() / "empty.glb");
  ASSERT_FALSE(written.ok());
  EXPECT_EQ(written.error().what, "cannot write glTF");
  EXPECT_NE(written.error().why.find("no frames"), std::string::npos) << written.error().why;
  EXPECT_FALSE(fs::exists(dir.path() / "empty.glb"));
}

TEST(GltfExport, RejectsInconsistentSkeleton) {
  anim::Motion motion = AuthoredMotion();
  motion.skeleton.parents[1] = 3;  // a parent after its child
  const Result<std::string> bytes = FormatGlb(motion);
  ASSERT_FALSE(bytes.ok());
  EXPECT_NE(bytes.error().why.find("skeleton"), std::string::npos) << bytes.error().why;
}

TEST(GltfExport, RejectsFrameArraysOfTheWrongSize) {
  anim::Motion motion = AuthoredMotion();
  motion.rotations.pop_back();
  const Result<std::string> bytes = FormatGlb(motion);
  ASSERT_FALSE(bytes.ok());
  EXPECT_EQ(bytes.error().where, "motion");
}

TEST(GltfExport, RejectsNonFiniteValuesNamingJointAndFrame) {
  anim::Motion motion = AuthoredMotion();
  motion.rotation_frames()(3, 2).x() = std::numeric_limits<double>::quiet_NaN();
  const Result<std::string> bytes = FormatGlb(motion);
  ASSERT_FALSE(bytes.ok());
  EXPECT_EQ(bytes.error().where, "joint 'Head' frame 3");
}

TEST(GltfExport, RejectsBadFrameRate) {
  anim::Motion motion = AuthoredMotion();
  motion.frame_rate = 0.0;
  EXPECT_FALSE(FormatGlb(motion).ok());
}

// The JSON library inside tinygltf throws on strings that are not UTF-8; that must come back as
// an Error, not an exception.
TEST(GltfExport, NonUtf8NameIsAnErrorNotAnException) {
  anim::Motion motion = AuthoredMotion();
  motion.skeleton.names[2] = "He\xff\xfe";
  std::optional<Result<std::string>> bytes;
  EXPECT_NO_THROW(bytes.emplace(FormatGlb(motion)));
  ASSERT_TRUE(bytes);
  EXPECT_FALSE(bytes->ok());
}

}  // namespace
}  // namespace tandem::io
