// The trained recognizer as JSON text (the file `tandem recognize train` writes). The module
// does not open files: io::ReadFile and io::WriteFileAtomic move the text.
//
// Layout (docs/recognition.md): {"format": "tandem-recognizer", "version": 2, "features": {...},
// "options": {...}, "actions": [{"name", "source_frames", "frames", "free", "threshold",
// "example"}]}, with "example" a flat array of num_frames x 30 numbers.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "tandem/core/error.h"
#include "tandem/recognition/recognizer.h"

namespace tandem::recognition {

// [bytes] The largest model file the tools read (io::ReadFile's limit); 10 actions of a few
// hundred frames take about 1 MB.
inline constexpr std::size_t kMaxModelFileBytes = std::size_t{256} << 20;

std::string ModelToJson(const RecognizerModel& model);

// Parses and checks a model; errors name `source` and the JSON path of the bad field
// ("actions[2].threshold").
Result<RecognizerModel> ModelFromJson(std::string_view text, std::string_view source);

}  // namespace tandem::recognition
