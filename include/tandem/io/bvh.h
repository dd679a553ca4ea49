// BVH (Biovision Hierarchy) motion capture files: reading and writing.
//
// The reader accepts what real files contain: any channel order on any joint (position channels
// on non-root joints too), End Sites, tabs, CRLF or CR line ends, blank lines, scientific
// notation, "Frame Time:" with any spacing, joint names with spaces or colons. It converts to
// Tandem's conventions: metres, Z up (the file's Y up becomes +Z, its +Z becomes -Y), unit
// quaternions. Every malformed input is a tandem::Error naming the file, line, column and why.
//
// Position channels: the root's add to its OFFSET (so a root OFFSET of 105 and a Yposition of 3
// put it at 108); a non-root joint's replace the matching OFFSET component (rigs that animate
// every joint's position write the full local translation). The writer inverts both.
//
// Limits (BvhReadOptions), so no input can make the reader allocate without bound: file size,
// joints, frames, and frames that the remaining bytes could not possibly hold.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/anim/motion.h"
#include "tandem/core/error.h"

namespace tandem::io {

// The length unit a file's numbers are in.
enum class LengthUnit {
  kMetres,
  kCentimetres,
  kInches,
  kCmu,     // CMU's capture unit: 1/0.45 inch (0.05644 m), used by the raw CMU conversions
  kCustom,  // set by the user with BvhReadOptions::scale
};

// "metres", "centimetres", "inches", "cmu", "custom".
std::string_view LengthUnitName(LengthUnit unit);
// Metres per file unit for a named unit (kCustom has none: 0).
double LengthUnitScale(LengthUnit unit);

struct BvhReadOptions {
  // [m per file unit] overrides unit detection when set (> 0).
  std::optional<double> scale;
  std::size_t max_file_bytes = std::size_t{1} << 30;  // 1 GiB
  int max_joints = 4096;
  int max_frames = 10'000'000;
};

struct BvhInfo {
  LengthUnit unit = LengthUnit::kMetres;
  double scale = 1.0;                 // [m per file unit] applied to every length
  bool scale_from_user = false;       // true if BvhReadOptions::scale chose it
  double rest_height_file_units = 0;  // standing height of the rest pose, in file units
  double frame_time = 0;              // [s] as the file states it
  std::vector<std::string> warnings;  // things accepted but worth telling the user
};

struct BvhClip {
  anim::Motion motion;
  BvhInfo info;
};

// Reads a BVH file. `path` names the file in errors.
Result<BvhClip> ReadBvh(const std::filesystem::path& path, const BvhReadOptions& options = {});

// Parses BVH text held in memory; `source_name` is used in error locations.
Result<BvhClip> ParseBvh(std::string_view text, std::string_view source_name,
                         const BvhReadOptions& options = {});

struct BvhWriteOptions {
  double scale = 1.0;  // [m per file unit]: lengths are divided by it (0.01 writes centimetres)
};

// BVH text for a motion: the skeleton's names, channel orders and End Sites as they are, frames
// converted back to the file convention (Y up, degrees). Euler angles stay continuous from frame
// to frame (no 360-degree jumps). Fails if a joint's channels cannot express its rotations.
Result<std::string> FormatBvh(const anim::Motion& motion, const BvhWriteOptions& options = {});

// Writes FormatBvh's text atomically (a temporary file renamed over the target).
Status WriteBvh(const anim::Motion& motion, const std::filesystem::path& path,
                const BvhWriteOptions& options = {});

}  // namespace tandem::io
