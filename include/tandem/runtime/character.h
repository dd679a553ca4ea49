// Loading a capture as a character: the BVH, its body model, its placement in the world, with
// the options every command that simulates shares (the CLI's --mass, --mapping, --scale).
//
// Usage:
//   auto c = runtime::LoadCharacter("actor", "walk.bvh", {.mass = 80});   // Result<...>
#pragma once

#include <string>

#include "tandem/control/simulation.h"
#include "tandem/core/error.h"

namespace tandem::runtime {

struct CharacterOptions {
  double mass = 70.0;          // [kg]
  std::string mapping;         // TOML body mapping, optional
  double scale = 0;            // [m per file unit], 0: detect
  double yaw = 0;              // [rad] placement in the world
  Vec3 offset = Vec3::Zero();  // [m]
};

struct LoadedCharacter {
  control::CharacterSetup setup;  // motion placed on the floor and in the world (its preparation
                                  // says how: leading frames, floor, placement)
  double file_scale = 1;          // [m per BVH unit] of the file, to write results in its unit
};

// Reads the BVH and prepares it (control::PrepareCharacter).
Result<LoadedCharacter> LoadCharacter(const std::string& name, const std::string& bvh,
                                      const CharacterOptions& options);

}  // namespace tandem::runtime
