#pragma once
/// @file
/// RHOMP_TEST_ASAN is defined where AddressSanitizer instruments the build: GCC says so with
/// __SANITIZE_ADDRESS__, clang with __has_feature(address_sanitizer).

#if defined(__SANITIZE_ADDRESS__)
#define RHOMP_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RHOMP_TEST_ASAN 1
#endif
#endif
