#include "tandem/runtime/character.h"

#include "tandem/io/body_mapping.h"
#include "tandem/io/bvh.h"

namespace tandem::runtime {

Result<LoadedCharacter> LoadCharacter(const std::string& name, const std::string& bvh,
                                      const CharacterOptions& args) {
  io::BvhReadOptions read;
  if (args.scale != 0) read.scale = args.scale;
  auto clip = io::ReadBvh(bvh, read);
  if (!clip) return clip.error();
  anim::BodyModelOptions options{.total_mass = args.mass};
  if (!args.mapping.empty()) {
    auto mapping = io::ReadBodyMapping(args.mapping);
    if (!mapping) return mapping.error();
    options.overrides = *mapping;
  }
  auto setup = control::PrepareCharacter(name, clip->motion, options, args.yaw, args.offset);
  if (!setup) {
    Error e = setup.error();
    e.where = bvh;
    return e;
  }
  return LoadedCharacter{std::move(*setup), clip->info.scale};
}

}  // namespace tandem::runtime
