#include "character.h"

namespace tandem::apps {

void AddCharacterOptions(CLI::App& cmd, runtime::CharacterOptions& options) {
  cmd.add_option("--mass", options.mass, "Total body mass [kg]")->check(CLI::PositiveNumber);
  cmd.add_option("--mapping", options.mapping, "TOML body mapping: [segments] pelvis = \"Hips\"");
  cmd.add_option("--scale", options.scale, "Metres per file unit (overrides unit detection)")
      ->check(CLI::PositiveNumber);
}

}  // namespace tandem::apps
