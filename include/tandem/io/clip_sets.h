// The TOML files of `tandem recognize`: ACTIONS.toml ([[action]] tables: name, clip, start,
// end; optional [[negative]] tables: clip, start, end, motion known to hold none of the actions)
// and TEST.toml ([[segment]] tables: clip, action, start, end). Clip paths are relative to
// the TOML file; times are seconds in the clip. Errors name file:line:column and the field.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tandem/core/error.h"
#include "tandem/io/example_constraints.h"

namespace tandem::io {

// One [[action]] or [[segment]] table. An action may also carry the example's stored
// constraints ([[action.constraint]] tables, tandem/io/example_constraints.h), which pose
// repair meets when the action is an LS example.
struct ClipSegmentSpec {
  std::string label;                           // action name ("none" allowed only in segments)
  std::filesystem::path clip;                  // resolved against the TOML file's folder
  std::optional<double> start;                 // [s] >= 0
  std::optional<double> end;                   // [s] > start
  std::string where;                           // "file:line:column" of the table, for later errors
  std::vector<ExampleConstraint> constraints;  // actions only; empty when none are stated
};

// Reads ACTIONS.toml: at least one [[action]] with a unique `name` and a `clip`.
Result<std::vector<ClipSegmentSpec>> ReadActionSet(const std::filesystem::path& file);
Result<std::vector<ClipSegmentSpec>> ParseActionSet(std::string_view text,
                                                    const std::filesystem::path& file);

// ACTIONS.toml with its [[negative]] tables (label "none"); ReadActionSet accepts no negatives.
struct TrainingSet {
  std::vector<ClipSegmentSpec> actions;
  std::vector<ClipSegmentSpec> negatives;
};
Result<TrainingSet> ReadTrainingSet(const std::filesystem::path& file);
Result<TrainingSet> ParseTrainingSet(std::string_view text, const std::filesystem::path& file);

// Reads TEST.toml: at least one [[segment]] with a `clip` and an `action` (a name or "none").
Result<std::vector<ClipSegmentSpec>> ReadSegmentSet(const std::filesystem::path& file);
Result<std::vector<ClipSegmentSpec>> ParseSegmentSet(std::string_view text,
                                                     const std::filesystem::path& file);

}  // namespace tandem::io
