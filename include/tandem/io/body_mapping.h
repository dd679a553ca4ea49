// Body mapping files (TOML): which skeleton joint starts which body segment, overriding the
// automatic choice of anim::BuildBodyModel. Format (docs/formats.md):
//
//   [segments]
//   pelvis = "Hips"
//   upper_arm_l = "LeftArm"
//
// Keys are anim::SegmentName()s; values are joint names of the skeleton.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>

#include "tandem/anim/body_model.h"
#include "tandem/core/error.h"

namespace tandem::io {

Result<std::map<anim::Segment, std::string>> ParseBodyMapping(std::string_view text,
                                                              std::string_view source_name);
Result<std::map<anim::Segment, std::string>> ReadBodyMapping(const std::filesystem::path& path);

}  // namespace tandem::io
