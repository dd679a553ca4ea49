// Whole-file reads and atomic writes: the only file access the other io functions use.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "tandem/core/error.h"

namespace tandem::io {

// The bytes of a file, refusing files larger than max_bytes.
Result<std::string> ReadFile(const std::filesystem::path& path, std::size_t max_bytes);

// Writes bytes to a temporary file beside `path`, flushes it and renames it over `path`, so a
// reader never sees a half-written file and a failed write leaves the old file intact.
Status WriteFileAtomic(const std::filesystem::path& path, std::string_view bytes);

}  // namespace tandem::io
