#include "character.h"

#include "tandem/io/body_mapping.h"
#include "tandem/io/bvh.h"

namespace tandem::apps {

void AddCharacterOptions(CLI::App& cmd, CharacterArgs& args) {
  cmd.add_option("--mass", args.mass, "Total body mass [kg]")->check(CLI::PositiveNumber);
  cmd.add_option("--mapping", args.mapping, "TOML body mapping: [segments] pelvis = \"Hips\"");
  cmd.add_option("--scale", args.scale, "Metres per file unit (overrides unit detection)")
      ->check(CLI::PositiveNumber);
}

Result<LoadedCharacter> LoadCharacter(const std::string& name, const std::string& bvh,
                                      const CharacterArgs& args) {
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

}  // namespace tandem::apps
