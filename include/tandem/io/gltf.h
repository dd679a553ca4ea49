// glTF 2.0 export of a motion (binary .glb).
#pragma once

#include <filesystem>
#include <string>

#include "tandem/anim/motion.h"
#include "tandem/core/error.h"

namespace tandem::io {

struct GltfExportOptions {
  std::string animation_name = "motion";
};

// Writes a .glb: one node per joint with its rest transform (glTF is Y up: converted back from
// Tandem's Z up), and one animation with the root's translation and every joint's rotation.
Status WriteGlb(const anim::Motion& motion, const std::filesystem::path& path,
                const GltfExportOptions& options = {});

}  // namespace tandem::io
