#include "character.h"

#include "tandem/anim/kinematics.h"
#include "tandem/anim/sampling.h"
#include "tandem/io/body_mapping.h"
#include "tandem/io/bvh.h"

namespace tandem::apps {

void AddCharacterOptions(CLI::App& cmd, CharacterArgs& args) {
  cmd.add_option("--mass", args.mass, "Total body mass [kg]")->check(CLI::PositiveNumber);
  cmd.add_option("--mapping", args.mapping, "TOML body mapping: [segments] pelvis = \"Hips\"");
  cmd.add_option("--scale", args.scale, "Metres per file unit (overrides unit detection)")
      ->check(CLI::PositiveNumber);
}

Result<LoadedCharacter> LoadCharacter(const std::string& bvh, const CharacterArgs& args) {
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
  // a pasted-on T-pose in front of the capture would teleport the character in its first step
  const int leading = anim::LeadingPoseFrames(clip->motion);
  if (leading > 0) {
    clip->motion = anim::ExtractRange(clip->motion, leading / clip->motion.frame_rate,
                                      clip->motion.duration());
  }
  auto body = anim::BuildBodyModel(clip->motion, options);
  if (!body) {
    Error e = body.error();
    e.where = bvh;
    return e;
  }
  const double floor = anim::EstimateFloorHeight(*body, clip->motion);
  return LoadedCharacter{std::move(clip->motion), std::move(*body), floor, clip->info.scale,
                         leading};
}

}  // namespace tandem::apps
