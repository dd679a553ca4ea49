// Reading [[...constraint]] tables (tandem/io/example_constraints.h) from a parsed TOML node;
// shared by the ACTIONS.toml and scene parsers.
#pragma once

#include <toml++/toml.h>

#include <string>
#include <vector>

#include "tandem/core/error.h"
#include "tandem/io/example_constraints.h"

namespace tandem::io::internal {

// `node` is the value of a `constraint` key; `path` is its place as the user writes it
// ("action[0].constraint"), `what` the operation errors name ("cannot read action list").
Result<std::vector<ExampleConstraint>> ReadExampleConstraints(const toml::node& node,
                                                              const std::string& path,
                                                              const std::string& what,
                                                              const std::string& file);

}  // namespace tandem::io::internal
