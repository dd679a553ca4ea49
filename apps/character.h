// Loading a capture as a character: the BVH, its body model and its floor height, with the
// options every command that simulates shares (--mass, --mapping, --scale).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "tandem/anim/body_model.h"
#include "tandem/core/error.h"

namespace tandem::apps {

struct CharacterArgs {
  double mass = 70.0;   // [kg]
  std::string mapping;  // TOML body mapping, optional
  double scale = 0;     // [m per file unit], 0: detect
};

void AddCharacterOptions(CLI::App& cmd, CharacterArgs& args);

struct LoadedCharacter {
  anim::Motion motion;
  anim::BodyModel body;
  double floor_height = 0;  // [m] EstimateFloorHeight
  double file_scale = 1;    // [m per BVH unit] of the file, to write results in its unit
  int skipped_frames = 0;   // leading pasted-on pose frames dropped (LeadingPoseFrames)
};

// Reads the BVH and builds its body model (reference pose: the first frame).
Result<LoadedCharacter> LoadCharacter(const std::string& bvh, const CharacterArgs& args);

}  // namespace tandem::apps
