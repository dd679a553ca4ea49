// Runs the tandem executable (or any command) through the shell for end-to-end CLI tests.
#pragma once

#include <string>

namespace tandem::testing {

struct CliRun {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// `s` in single quotes for /bin/sh, embedded quotes escaped.
std::string ShellQuote(const std::string& s);

// Runs `program args` (args as shell words, quoted by the caller) and returns its exit code,
// stdout and stderr.
CliRun RunCli(const std::string& program, const std::string& args);

}  // namespace tandem::testing
