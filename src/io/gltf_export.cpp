#include "tandem/io/gltf.h"

namespace tandem::io {

Status WriteGlb(const anim::Motion&, const std::filesystem::path& path, const GltfExportOptions&) {
  return Error{"cannot write glTF", path.string(), "not implemented yet"};
}

}  // namespace tandem::io
