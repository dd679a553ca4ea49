// model.json of `tandem cipc analyze` with its takes, read back by `tandem cipc synth` and
// `tandem serve --cipc` (docs/cipc.md).
#pragma once

#include <CLI/CLI.hpp>
#include <array>
#include <string>
#include <vector>

#include "commands.h"
#include "tandem/cipc/capture.h"
#include "tandem/cipc/model_file.h"
#include "tandem/cipc/synth.h"
#include "tandem/io/bvh.h"

namespace tandem::apps {

// What synthesis reads from model.json (tandem/cipc/model_file.h).
using ModelFile = cipc::CipcModelFile;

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
