// model.json of `tandem cipc analyze`, read back by `tandem cipc synth` (docs/cipc.md).
#pragma once

#include <CLI/CLI.hpp>

#include "commands.h"

namespace tandem::apps {

// 2: linear pendulum dynamics, start_state, lqr_weights and absolute take_paths (synthesis).
// Version 1 files simulated the exact pendulum and cannot be replayed by this version.
inline constexpr int kCipcModelVersion = 2;

// Adds `tandem cipc synth` under `tandem cipc` and returns what runs it.
CommandRunner AddCipcSynthSubcommand(CLI::App& cipc);

}  // namespace tandem::apps
