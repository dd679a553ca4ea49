// What the fuzz targets share: a property that fails stops the run with a report (libFuzzer
// keeps the input that broke it as the reproducer), and a reader's refusal must say why.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace tandem::fuzz {

[[noreturn]] inline void Fail(std::string_view what, const std::string& detail = {}) {
  std::fprintf(stderr, "fuzz: property violated: %.*s\n%s\n", static_cast<int>(what.size()),
               what.data(), detail.c_str());
  std::abort();
}

inline void Check(bool ok, std::string_view what, const std::string& detail = {}) {
  if (!ok) Fail(what, detail);
}

// True if `result` (a tandem::Result) is an error, which must carry a reason; `reader` names
// the reader in the report.
template <class R>
bool Refused(const R& result, std::string_view reader) {
  if (result) return false;
  Check(!result.error().why.empty(), reader, "an error without a reason");
  return true;
}

}  // namespace tandem::fuzz
