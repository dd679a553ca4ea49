#include "tandem/core/assert.h"

#include <cstdio>
#include <cstdlib>

namespace tandem::detail {

void AssertFailed(const char* condition, const char* message, const char* file, int line) {
  std::fprintf(stderr, "%s:%d: assertion failed: %s (%s)\n", file, line, condition, message);
  std::abort();
}

}  // namespace tandem::detail
