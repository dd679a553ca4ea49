// libFuzzer target for the BVH reader and writer.
//
// Any input may fail to parse (that is a tandem::Error, never a crash). An input that parses
// must give a clip that is finite and consistent, and that the writer can write and the reader
// read back with the same skeleton layout and frame count: the write -> read identity that the
// round-trip tests check on real files, here on every input the fuzzer invents.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "check.h"
#include "tandem/anim/motion.h"
#include "tandem/io/bvh.h"

namespace {

using tandem::fuzz::Check;
using tandem::fuzz::Fail;

// Small limits keep every input fast; they are the reader's own documented guards.
tandem::io::BvhReadOptions FuzzOptions() {
  tandem::io::BvhReadOptions options;
  options.max_file_bytes = std::size_t{1} << 22;  // FormatBvh's text may exceed the input
  options.max_joints = 512;
  options.max_frames = 100'000;
  return options;
}

// True if some joint lists two rotation channels of the same axis back to back: FormatBvh's one
// documented refusal ("cannot express a general rotation").
bool HasRepeatedRotationAxis(const tandem::anim::Skeleton& skeleton) {
  for (const auto& channels : skeleton.channels) {
    int previous = -1;
    for (tandem::anim::Channel c : channels) {
      if (tandem::anim::IsPositionChannel(c)) continue;
      const int axis = tandem::anim::ChannelAxis(c);
      if (axis == previous) return true;
      previous = axis;
    }
  }
  return false;
}

void CheckClip(const tandem::anim::Motion& motion, const char* which) {
  const std::size_t cells =
      static_cast<std::size_t>(motion.num_frames) * static_cast<std::size_t>(motion.num_joints());
  Check(motion.skeleton.Validate(), which, "skeleton fails Validate()");
  Check(motion.num_frames >= 1, which, "no frames");
  Check(motion.translations.size() == cells && motion.rotations.size() == cells, which,
        "frame arrays do not match num_frames x num_joints");
  Check(std::isfinite(motion.frame_rate) && motion.frame_rate > 0, which,
        "frame rate is not a positive finite number: " + std::to_string(motion.frame_rate));
  for (std::size_t i = 0; i < cells; ++i) {
    Check(motion.translations[i].allFinite(), which,
          "non-finite translation at cell " + std::to_string(i));
    Check(motion.rotations[i].coeffs().allFinite(), which,
          "non-finite rotation at cell " + std::to_string(i));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const tandem::io::BvhReadOptions options = FuzzOptions();
  auto clip = tandem::io::ParseBvh(text, "fuzz.bvh", options);
  if (!clip) {
    Check(!clip.error().why.empty(), "an error without a reason");
    return 0;
  }
  const tandem::anim::Motion& motion = clip->motion;
  CheckClip(motion, "parsed clip is inconsistent");

  auto written = tandem::io::FormatBvh(motion);
  if (!written) {
    Check(HasRepeatedRotationAxis(motion.skeleton), "FormatBvh failed on a parsed clip",
          written.error().message());
    return 0;
  }
  auto again = tandem::io::ParseBvh(*written, "formatted.bvh", options);
  if (!again) Fail("re-parse of FormatBvh output failed", again.error().message());
  const tandem::anim::Motion& back = again->motion;
  CheckClip(back, "re-parsed clip is inconsistent");
  Check(back.num_joints() == motion.num_joints(), "joint count changed",
        std::to_string(motion.num_joints()) + " -> " + std::to_string(back.num_joints()));
  Check(back.num_frames == motion.num_frames, "frame count changed",
        std::to_string(motion.num_frames) + " -> " + std::to_string(back.num_frames));
  Check(back.skeleton.names == motion.skeleton.names, "joint names changed");
  Check(back.skeleton.parents == motion.skeleton.parents, "joint parents changed");
  Check(back.skeleton.channels == motion.skeleton.channels, "channel layout changed");
  return 0;
}
