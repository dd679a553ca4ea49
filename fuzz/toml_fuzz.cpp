// libFuzzer target for the TOML files users write: scenes (io/scene.h), ACTIONS.toml and TEST.toml
// (io/clip_sets.h) and body mappings (io/body_mapping.h).
//
// Every input goes to every reader (they share the TOML parser and io's table reader, so an input
// that gets far in one gets far in the others). Each must give its result or a tandem::Error with
// a reason and a place, never a crash; a parsed file's values must be in the ranges its header
// promises.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "check.h"
#include "tandem/io/body_mapping.h"
#include "tandem/io/clip_sets.h"
#include "tandem/io/scene.h"

namespace {

using tandem::fuzz::Check;
using tandem::fuzz::Refused;

namespace io = tandem::io;

void CheckSegments(const std::vector<io::ClipSegmentSpec>& segments, const char* reader) {
  for (const io::ClipSegmentSpec& s : segments) {
    Check(!s.label.empty() && !s.clip.empty(), reader, "a segment without a label or clip");
    Check(!s.start || (std::isfinite(*s.start) && *s.start >= 0), reader, "start out of range");
    Check(!s.end || (std::isfinite(*s.end) && *s.end > s.start.value_or(0)), reader,
          "end out of range");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::filesystem::path file = "/fuzz/input.toml";

  if (auto scene = io::ParseScene(text, file); !Refused(scene, "ParseScene")) {
    Check(scene->duration > 0 && std::isfinite(scene->duration), "ParseScene", "duration");
    Check(scene->timestep > 0 && scene->timestep <= 0.05, "ParseScene", "timestep");
  }
  if (auto set = io::ParseTrainingSet(text, file); !Refused(set, "ParseTrainingSet")) {
    Check(!set->actions.empty(), "ParseTrainingSet", "no action");
    CheckSegments(set->actions, "ParseTrainingSet");
    CheckSegments(set->negatives, "ParseTrainingSet");
  }
  if (auto segments = io::ParseSegmentSet(text, file); !Refused(segments, "ParseSegmentSet")) {
    Check(!segments->empty(), "ParseSegmentSet", "no segment");
    CheckSegments(*segments, "ParseSegmentSet");
  }
  if (auto mapping = io::ParseBodyMapping(text, "fuzz.toml")) {
    for (const auto& [segment, joint] : *mapping) {
      Check(!joint.empty(), "ParseBodyMapping", "an empty joint name");
    }
  } else {
    Check(!mapping.error().why.empty(), "ParseBodyMapping", "an error without a reason");
  }
  return 0;
}
