// Reading [[...constraint]] tables (tandem/io/example_constraints.h) from a parsed TOML node;
// shared by the ACTIONS.toml and scene parsers.
#pragma once

#include <toml++/toml.h>

#include <string>
#include <vector>

#include "tandem/core/error.h"
#include "tandem/io/example_constraints.h"
#include "toml_reader.h"

namespace tandem::io::internal {

// `node` is the value of a `constraint` key; `path` is its place as the user writes it
// ("action[0].constraint"); errors are the locator's (its file and operation).
Result<std::vector<ExampleConstraint>> ReadExampleConstraints(const toml::node& node,
                                                              const std::string& path,
                                                              const Locator& locator);

}  // namespace tandem::io::internal
