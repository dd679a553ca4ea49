// The command-line options of a character loaded from a capture (runtime/character.h).
#pragma once

#include <CLI/CLI.hpp>

#include "tandem/runtime/character.h"

namespace tandem::apps {

void AddCharacterOptions(CLI::App& cmd, runtime::CharacterOptions& options);

}  // namespace tandem::apps
