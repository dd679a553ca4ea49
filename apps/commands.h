// The tandem CLI's subcommands. Each registers itself on the app and runs when chosen; a run
// returns the process exit code and prints a one-line reason on failure.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace tandem::apps {

using CommandRunner = std::function<int()>;

// Adds `tandem info` and returns what runs it.
CommandRunner AddInfoCommand(CLI::App& app);
// Adds `tandem convert` and returns what runs it.
CommandRunner AddConvertCommand(CLI::App& app);
// Adds `tandem model export` and returns what runs it.
CommandRunner AddModelCommand(CLI::App& app);
// Adds `tandem run` and returns what runs it.
CommandRunner AddRunCommand(CLI::App& app);
// Adds `tandem cipc analyze` and returns what runs it.
CommandRunner AddCipcCommand(CLI::App& app);

// Adds `tandem recognize train|run|eval` and returns what runs it.
CommandRunner AddRecognizeCommand(CLI::App& app);
// Adds `tandem serve` and `tandem perform` (built with TANDEM_BUILD_SERVER).
CommandRunner AddServeCommand(CLI::App& app);
CommandRunner AddPerformCommand(CLI::App& app);

// Prints "tandem: <message>" on stderr and returns exit code 1.
int Fail(const std::string& message);

}  // namespace tandem::apps
