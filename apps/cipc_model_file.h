// model.json of `tandem cipc analyze`, read back by `tandem cipc synth` (docs/cipc.md).
#pragma once

#include <CLI/CLI.hpp>
#include <array>
#include <string>
#include <vector>

#include "commands.h"
#include "tandem/cipc/capture.h"
#include "tandem/cipc/synth.h"
#include "tandem/io/bvh.h"

namespace tandem::apps {

// 2: linear pendulum dynamics, start_state, lqr_weights and absolute take_paths (synthesis).
// Version 1 files simulated the exact pendulum and cannot be replayed by this version.
inline constexpr int kCipcModelVersion = 2;

// What synthesis reads from model.json.
struct ModelFile {
  cipc::CipcReference reference;  // without the captured distance (that comes from the takes)
  std::array<std::string, 2> take_names;
  std::array<std::string, 2> take_paths;  // absolute, as analyze wrote them ("" if absent)
  double total_mass = 70;
  std::array<std::vector<cipc::Vec2>, 2> captured_com;
  std::array<std::vector<cipc::Vec2>, 2> pendulum_com;
};

// A model with its two takes, checked against each other: what `tandem cipc synth` and
// `tandem serve --cipc` start from.
struct CipcSession {
  ModelFile file;
  std::array<std::string, 2> take_paths;
  std::array<io::BvhClip, 2> clips;
  cipc::PairCapture capture;
  cipc::CipcReference reference;  // with the captured distance
};

// Reads model.json, finds its takes (`takes` if given: two paths; else the paths in the model,
// then beside it) and checks they are the ones it was fitted to; errors name the file and key.
Result<CipcSession> LoadCipcSession(const std::string& model,
                                    const std::vector<std::string>& takes);

// Adds `tandem cipc synth` under `tandem cipc` and returns what runs it.
CommandRunner AddCipcSynthSubcommand(CLI::App& cipc);

}  // namespace tandem::apps
