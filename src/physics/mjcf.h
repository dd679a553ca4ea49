// MJCF generation (module-private): plain text, so it is testable without MuJoCo.
#pragma once

#include <string>

#include "tandem/physics/world.h"

namespace tandem::physics {

// The whole world: options, defaults per character, ground, characters, objects, exclusions.
// MuJoCo names: "<character>/<segment>" for bodies, joints and geoms, "object/<name>", "ground".
std::string WorldXml(const WorldSpec& spec);

}  // namespace tandem::physics
