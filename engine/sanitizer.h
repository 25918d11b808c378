// Whether this translation unit is built with AddressSanitizer (scripts/test's second pass): GCC
// says so with __SANITIZE_ADDRESS__, clang with __has_feature(address_sanitizer). A build fact,
// not engine state: the viewer's soak (app/gui/bench.cpp) reads ASan's live bytes instead of
// glibc's, and a test may run a smaller share of a large case under it, saying so with MESSAGE
// (the Release pass runs it whole; what the sanitizers look for, memory errors and undefined
// behaviour, does not need the size).
#pragma once

#if defined(__SANITIZE_ADDRESS__)
#define VANTAGE_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VANTAGE_ASAN 1
#endif
#endif
#ifndef VANTAGE_ASAN
#define VANTAGE_ASAN 0
#endif

namespace vantage {
inline constexpr bool kAddressSanitizer = VANTAGE_ASAN != 0;
}  // namespace vantage
