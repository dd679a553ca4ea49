// glTF 2.0 binary export: nodes per joint, a skin, one LINEAR animation, all in Y up.
#include <fmt/format.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/io/file.h"
#include "tandem/io/gltf.h"
#include "y_up.h"

namespace tandem::io {
namespace {

constexpr std::string_view kWhat = "cannot write glTF";
// byteOffset is serialized as an int by tinygltf, and GLB chunk lengths are 32-bit
constexpr std::size_t kMaxBinaryBytes = std::numeric_limits<std::int32_t>::max();
// [m] a non-root joint whose translation stays this close to its rest offset gets no channel:
// rigs with position channels on every joint carry sub-micron noise (1e-6 cm in Bandai's files)
constexpr double kStaticTranslationTolerance = 1e-6;

Error MotionError(std::string where, std::string why) {
  return Error{std::string(kWhat), std::move(where), std::move(why)};
}

bool IsFinite(const Vec3& v) { return v.allFinite(); }
bool IsFinite(const Quat& q) { return q.coeffs().allFinite(); }

// Checks everything the exporter relies on, so building the model cannot fail halfway.
Status ValidateMotion(const anim::Motion& motion) {
  const anim::Skeleton& sk = motion.skeleton;
  if (!sk.Validate()) return MotionError("motion", "the skeleton is inconsistent");
  const int n = sk.num_joints();
  if (n < 1) return MotionError("motion", "the skeleton has no joints");
  if (motion.num_frames < 1) return MotionError("motion", "the motion has no frames");
  if (!(motion.frame_rate > 0.0) || !std::isfinite(motion.frame_rate)) {
    return MotionError(
        "motion", fmt::format("the frame rate {} is not positive and finite", motion.frame_rate));
  }
  const std::size_t elements = static_cast<std::size_t>(motion.num_frames) * n;
  if (motion.translations.size() != elements || motion.rotations.size() != elements) {
    return MotionError("motion", fmt::format("the frames hold {} translations and {} rotations "
                                             "for {} frames of {} joints",
                                             motion.translations.size(), motion.rotations.size(),
                                             motion.num_frames, n));
  }
  for (int j = 0; j < n; ++j) {
    if (!IsFinite(sk.rest_offsets[j]) || (sk.end_sites[j] && !IsFinite(*sk.end_sites[j]))) {
      return MotionError(fmt::format("joint '{}'", sk.names[j]), "a rest offset is not finite");
    }
  }
  const auto tr = motion.translation_frames();
  const auto rot = motion.rotation_frames();
  for (int f = 0; f < motion.num_frames; ++f) {
    for (int j = 0; j < n; ++j) {
      if (!IsFinite(tr(f, j)) || !IsFinite(rot(f, j)) || !(rot(f, j).norm() > 0.0)) {
        return MotionError(fmt::format("joint '{}' frame {}", sk.names[j], f),
                           "the translation or rotation is not finite (or the rotation is zero)");
      }
    }
  }
  return {};
}

// Frame times in single precision; importers need them strictly increasing.
Result<std::vector<float>> FrameTimes(const anim::Motion& motion) {
  std::vector<float> times(motion.num_frames);
  for (int f = 0; f < motion.num_frames; ++f) {
    times[f] = static_cast<float>(f / motion.frame_rate);
    if (f > 0 && !(times[f] > times[f - 1])) {
      return MotionError(fmt::format("motion frame {}", f),
                         fmt::format("frame times at {} Hz are no longer distinct in single "
                                     "precision after {} s",
                                     motion.frame_rate, times[f]));
    }
  }
  return times;
}

// One binary buffer; every view starts 4-byte aligned (all data here is float anyway).
class BinaryBuilder {
 public:
  explicit BinaryBuilder(tinygltf::Model& model) : model_(model) { model_.buffers.emplace_back(); }

  // Appends the floats as a new buffer view and returns its index.
  int AddView(const std::vector<float>& values, std::string name) {
    std::vector<unsigned char>& data = model_.buffers[0].data;
    data.resize((data.size() + 3) / 4 * 4, 0);
    tinygltf::BufferView view;
    view.name = std::move(name);
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = values.size() * sizeof(float);
    const std::size_t offset = data.size();
    data.resize(offset + view.byteLength);
    if (!values.empty()) std::memcpy(data.data() + offset, values.data(), view.byteLength);
    model_.bufferViews.push_back(std::move(view));
    return static_cast<int>(model_.bufferViews.size()) - 1;
  }

  // A float accessor of `count` elements of `type` at a byte offset inside a view.
  int AddAccessor(int view, std::size_t byte_offset, std::size_t count, int type,
                  std::vector<double> min_values = {}, std::vector<double> max_values = {}) {
    tinygltf::Accessor accessor;
    accessor.bufferView = view;
    accessor.byteOffset = byte_offset;
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    accessor.count = count;
    accessor.type = type;
    accessor.minValues = std::move(min_values);
    accessor.maxValues = std::move(max_values);
    model_.accessors.push_back(std::move(accessor));
    return static_cast<int>(model_.accessors.size()) - 1;
  }

 private:
  tinygltf::Model& model_;
};

void AppendVec3(std::vector<float>& out, const Vec3& v) {
  for (int k = 0; k < 3; ++k) out.push_back(static_cast<float>(v[k]));
}

// Joint nodes (index = joint index), then End Site nodes; returns the skin's joint list.
std::vector<int> AddNodes(const anim::Skeleton& sk, const GltfExportOptions& options,
                          tinygltf::Model& model) {
  const int n = sk.num_joints();
  model.nodes.resize(n);
  for (int j = 0; j < n; ++j) {
    tinygltf::Node& node = model.nodes[j];
    node.name = sk.names[j];
    const Vec3 t = yup::ToFilePosition(sk.rest_offsets[j]);
    node.translation = {t.x(), t.y(), t.z()};
    // children in index order, the order the skeleton lists them
    if (sk.parents[j] >= 0) model.nodes[sk.parents[j]].children.push_back(j);
  }
  std::vector<int> skin_joints(n);
  for (int j = 0; j < n; ++j) skin_joints[j] = j;
  if (options.include_end_sites) {
    for (int j = 0; j < n; ++j) {
      if (!sk.end_sites[j]) continue;
      tinygltf::Node tip;
      tip.name = sk.names[j] + "_end";
      const Vec3 t = yup::ToFilePosition(*sk.end_sites[j]);
      tip.translation = {t.x(), t.y(), t.z()};
      const int index = static_cast<int>(model.nodes.size());
      model.nodes.push_back(std::move(tip));
      model.nodes[j].children.push_back(index);
      skin_joints.push_back(index);
    }
  }
  return skin_joints;
}

// The skin's inverse bind matrices: the inverse rest world transform of each skin joint.
void AddSkin(std::vector<int> skin_joints, tinygltf::Model& model, BinaryBuilder& bin) {
  // rest world transforms of every node (identity rotations, so only translations add up)
  std::vector<Vec3> rest_world(model.nodes.size(), Vec3::Zero());
  std::vector<int> node_parent(model.nodes.size(), -1);
  for (std::size_t i = 0; i < model.nodes.size(); ++i) {
    for (int c : model.nodes[i].children) node_parent[c] = static_cast<int>(i);
  }
  // joint nodes are topological, and End Site nodes come after their joints
  for (std::size_t i = 0; i < model.nodes.size(); ++i) {
    const auto& t = model.nodes[i].translation;
    const Vec3 local(t[0], t[1], t[2]);
    rest_world[i] = node_parent[i] < 0 ? local : rest_world[node_parent[i]] + local;
  }
  std::vector<float> matrices;
  matrices.reserve(skin_joints.size() * 16);
  for (int node : skin_joints) {
    const Mat4 inverse = Transform{Quat::Identity(), rest_world[node]}.Inverse().Matrix();
    // glTF matrices are column-major, as Eigen's default storage
    for (int k = 0; k < 16; ++k) matrices.push_back(static_cast<float>(inverse.data()[k]));
  }
  const int view = bin.AddView(matrices, "inverse_bind_matrices");
  tinygltf::Skin skin;
  skin.name = "skeleton";
  skin.inverseBindMatrices = bin.AddAccessor(view, 0, skin_joints.size(), TINYGLTF_TYPE_MAT4);
  skin.skeleton = 0;
  skin.joints = std::move(skin_joints);
  model.skins.push_back(std::move(skin));
}

void AddAnimation(const anim::Motion& motion, const std::vector<float>& times,
                  const GltfExportOptions& options, tinygltf::Model& model, BinaryBuilder& bin) {
  const anim::Skeleton& sk = motion.skeleton;
  const int n = sk.num_joints();
  const int nf = motion.num_frames;
  const auto tr = motion.translation_frames();
  const auto rot = motion.rotation_frames();

  tinygltf::Animation animation;
  animation.name = options.animation_name;
  const int time_view = bin.AddView(times, "times");
  const int input = bin.AddAccessor(time_view, 0, times.size(), TINYGLTF_TYPE_SCALAR,
                                    {times.front()}, {times.back()});
  auto add_channel = [&](int node, int output, const char* path) {
    tinygltf::AnimationSampler sampler;
    sampler.input = input;
    sampler.output = output;
    sampler.interpolation = "LINEAR";
    animation.samplers.push_back(std::move(sampler));
    tinygltf::AnimationChannel channel;
    channel.sampler = static_cast<int>(animation.samplers.size()) - 1;
    channel.target_node = node;
    channel.target_path = path;
    animation.channels.push_back(std::move(channel));
  };

  // translations: all channels in one view, one accessor each
  std::vector<int> moving;
  for (int j = 0; j < n; ++j) {
    bool at_rest = j > 0;
    for (int f = 0; f < nf && at_rest; ++f) {
      at_rest =
          (tr(f, j) - sk.rest_offsets[j]).cwiseAbs().maxCoeff() <= kStaticTranslationTolerance;
    }
    if (!at_rest) moving.push_back(j);
  }
  std::vector<float> translations;
  translations.reserve(moving.size() * nf * 3);
  for (int j : moving) {
    for (int f = 0; f < nf; ++f) AppendVec3(translations, yup::ToFilePosition(tr(f, j)));
  }
  const int translation_view = bin.AddView(translations, "translations");
  for (std::size_t k = 0; k < moving.size(); ++k) {
    const std::size_t offset = k * nf * 3 * sizeof(float);
    add_channel(moving[k], bin.AddAccessor(translation_view, offset, nf, TINYGLTF_TYPE_VEC3),
                "translation");
  }

  // rotations of every joint, xyzw
  std::vector<float> rotations;
  rotations.reserve(static_cast<std::size_t>(n) * nf * 4);
  for (int j = 0; j < n; ++j) {
    Quat previous = Quat::Identity();
    for (int f = 0; f < nf; ++f) {
      Quat q = yup::ToFileRotation(rot(f, j)).normalized();
      // q and -q are the same rotation, but component-wise LINEAR would turn the long way
      if (f > 0 && q.dot(previous) < 0.0) q.coeffs() = -q.coeffs();
      previous = q;
      for (int k = 0; k < 4; ++k) rotations.push_back(static_cast<float>(q.coeffs()[k]));
    }
  }
  const int rotation_view = bin.AddView(rotations, "rotations");
  for (int j = 0; j < n; ++j) {
    const std::size_t offset = static_cast<std::size_t>(j) * nf * 4 * sizeof(float);
    add_channel(j, bin.AddAccessor(rotation_view, offset, nf, TINYGLTF_TYPE_VEC4), "rotation");
  }
  model.animations.push_back(std::move(animation));
}

}  // namespace

Result<std::string> FormatGlb(const anim::Motion& motion, const GltfExportOptions& options) {
  if (Status valid = ValidateMotion(motion); !valid) return valid.error();
  Result<std::vector<float>> times = FrameTimes(motion);
  if (!times) return times.error();

  // refuse clips whose binary chunk could not be addressed, before allocating it
  const anim::Skeleton& sk = motion.skeleton;
  const std::size_t n = sk.num_joints();
  const std::size_t nf = motion.num_frames;
  const std::size_t max_bytes = sizeof(float) * (nf + 16 * 2 * n + nf * n * (3 + 4));
  if (max_bytes > kMaxBinaryBytes) {
    return MotionError("motion", fmt::format("{} frames of {} joints need up to {} bytes, more "
                                             "than one .glb can hold ({})",
                                             nf, n, max_bytes, kMaxBinaryBytes));
  }

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "Tandem";
  BinaryBuilder bin(model);
  std::vector<int> skin_joints = AddNodes(sk, options, model);
  AddSkin(std::move(skin_joints), model, bin);
  AddAnimation(motion, *times, options, model, bin);
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(std::move(scene));
  model.defaultScene = 0;

  // tinygltf reports failure by return value, but its JSON library throws (e.g. on names that
  // are not UTF-8); nothing may escape this boundary
  std::ostringstream out(std::ios::out | std::ios::binary);
  try {
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/false,
                                       /*writeBinary=*/true)) {
      return MotionError("motion", "tinygltf could not serialize the model");
    }
  } catch (const std::exception& e) {
    return MotionError("motion", fmt::format("serializing the model failed: {}", e.what()));
  }
  return out.str();
}

Status WriteGlb(const anim::Motion& motion, const std::filesystem::path& path,
                const GltfExportOptions& options) {
  Result<std::string> bytes = FormatGlb(motion, options);
  if (!bytes) return bytes.error();
  if (Status written = WriteFileAtomic(path, *bytes); !written) {
    return Error{std::string(kWhat), path.string(), written.error().why};
  }
  return {};
}

}  // namespace tandem::io
