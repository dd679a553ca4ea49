#include "tandem/core/error.h"

#include <fmt/format.h>

namespace tandem {

std::string Error::message() const {
  std::string out;
  if (!where.empty()) out += where + ": ";
  out += what;
  if (!why.empty()) out += ": " + why;
  return out;
}

std::string FilePlace(const std::string& file, int line, int column) {
  std::string where = file;
  if (line > 0) where += fmt::format(":{}", line);
  if (line > 0 && column > 0) where += fmt::format(":{}", column);
  return where;
}

Error MakeFileError(std::string what, const std::string& file, int line, int column,
                    std::string why) {
  return Error{std::move(what), FilePlace(file, line, column), std::move(why), line, column};
}

}  // namespace tandem
