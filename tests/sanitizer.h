// kSanitized: whether this test binary is built with AddressSanitizer (scripts/test's second pass).
// GCC says so with __SANITIZE_ADDRESS__, clang with __has_feature(address_sanitizer). A test may
// run a smaller share of a large case under it, saying so with MESSAGE: the Release pass runs it
// whole, and what the sanitizers look for (memory errors, undefined behaviour) does not need the
// size.
#pragma once

#if defined(__SANITIZE_ADDRESS__)
#define VANTAGE_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VANTAGE_TEST_SANITIZED 1
#endif
#endif
#ifndef VANTAGE_TEST_SANITIZED
#define VANTAGE_TEST_SANITIZED 0
#endif

namespace vantage::test {
inline constexpr bool kSanitized = VANTAGE_TEST_SANITIZED != 0;
}  // namespace vantage::test
