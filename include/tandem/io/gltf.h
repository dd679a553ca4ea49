// glTF 2.0 export of a motion (binary .glb).
//
// The file is natively Y up (glTF's convention): every node's rest translation, animated
// translation and rotation is converted from Tandem's Z up with the same mapping as BVH files
// (world (x, y, z) -> file (x, z, -y)), so no wrapper node is needed and the numbers an importer
// shows are the file's own.
//
// Layout: node j is joint j (name, children, rest offset as translation, identity rotation);
// End Site nodes "<joint>_end" follow the joints. One scene holds the root. One skin lists the
// joint nodes (then the End Site nodes) with their inverse rest world matrices, so importers build
// an armature from it; the file has no mesh. One animation samples every frame with LINEAR
// interpolation: the root's translation, the translation of every other joint whose position is
// not its rest offset in some frame, and every joint's rotation (unit quaternions, sign-continuous
// from frame to frame so that component-wise interpolation takes the short way too).
#pragma once

#include <filesystem>
#include <string>

#include "tandem/anim/motion.h"
#include "tandem/core/error.h"

namespace tandem::io {

struct GltfExportOptions {
  std::string animation_name = "motion";
  // Adds a leaf node "<joint>_end" at each End Site (also a skin joint), so importers can draw
  // the last bone of each chain.
  bool include_end_sites = true;
};

// The bytes of a .glb for a motion. Fails (without throwing) if the motion is empty, its
// skeleton or frame arrays are inconsistent, a value is not finite, or its frame times cannot be
// told apart in single precision.
Result<std::string> FormatGlb(const anim::Motion& motion, const GltfExportOptions& options = {});

// Writes FormatGlb's bytes atomically (a temporary file renamed over the target).
Status WriteGlb(const anim::Motion& motion, const std::filesystem::path& path,
                const GltfExportOptions& options = {});

}  // namespace tandem::io
