#pragma once
/// @file
/// Counts every allocation of the process while `counting` is set, for the no-allocation tests
/// (Eigen's malloc guard asserts only without NDEBUG; this sees Eigen, std containers, Simbody and
/// FCL). A normal build replaces malloc, forwarding to glibc's; under AddressSanitizer, which owns
/// malloc, the sanitizer's allocation hook counts instead. Include it in one translation unit of a
/// test executable.

#include <atomic>
#include <cstddef>

#include "address_sanitizer.hpp"

namespace rhomp::test {
inline std::atomic<bool> counting{false};
inline std::atomic<long> allocations{0};
inline void countAllocation() {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace rhomp::test

#if defined(RHOMP_TEST_ASAN)
// sanitizer/allocator_interface.h (clang ships it, GCC 12 does not; libasan has the function).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace rhomp::test {
inline const bool kAllocationHookInstalled = __sanitizer_install_malloc_and_free_hooks(
    [](const volatile void*, std::size_t) { countAllocation(); }, [](const volatile void*) {}) != 0;
}  // namespace rhomp::test
#else
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) {
  rhomp::test::countAllocation();
  return __libc_malloc(size);
}
#endif
