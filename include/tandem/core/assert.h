// TANDEM_ASSERT(cond, "why"): for caller bugs only, never for bad input (that is a tandem::Error).
// Active unless NDEBUG is defined; prints the condition, the message and the place, then aborts.
#pragma once

namespace tandem::detail {
[[noreturn]] void AssertFailed(const char* condition, const char* message, const char* file,
                               int line);
}  // namespace tandem::detail

#ifdef NDEBUG
#define TANDEM_ASSERT(cond, msg) ((void)0)
#else
#define TANDEM_ASSERT(cond, msg) \
  ((cond) ? (void)0 : ::tandem::detail::AssertFailed(#cond, msg, __FILE__, __LINE__))
#endif
