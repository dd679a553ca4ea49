// The one place tests and benchmarks find the shared motion-capture folder.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace tandem::testing {

// ../shared/data/mocap relative to the source tree (or $TANDEM_MOCAP_DIR). Fails the calling
// test loudly (GTest fatal failure in tests, abort elsewhere) if the folder is missing.
std::filesystem::path MocapDir();

// Every .bvh file in MocapDir(), sorted by name.
std::vector<std::filesystem::path> MocapFiles();

// The source tree's root ($TANDEM_SOURCE_DIR, set by ctest, or the compiled-in path).
std::filesystem::path SourceDir();

}  // namespace tandem::testing
