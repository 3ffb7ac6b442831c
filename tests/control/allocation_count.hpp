#pragma once
// Allocation counting for the "does not allocate" tests of the controllers: while counting() is
// on, every malloc and operator new of the test program adds one to allocations(). The counting
// allocator (allocation_count_test.cpp) replaces glibc's malloc and the global operator new; it
// is compiled only with glibc and without AddressSanitizer, which replaces them itself
// (UPDRAFT_COUNT_ALLOCATIONS is then defined). Tests skip otherwise.

#include <atomic>

// GCC says AddressSanitizer by __SANITIZE_ADDRESS__, clang by __has_feature(address_sanitizer).
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define UPDRAFT_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define UPDRAFT_ASAN 1
#endif
#if defined(__GLIBC__) && !defined(UPDRAFT_ASAN)
#define UPDRAFT_COUNT_ALLOCATIONS 1
#endif

namespace updraft::testing {

std::atomic<bool>& counting();
std::atomic<long>& allocations();

// Counts the allocations of one scope: allocations() is reset on construction.
class CountAllocations {
 public:
  CountAllocations() {
    allocations() = 0;
    counting() = true;
  }
  ~CountAllocations() { counting() = false; }
  long count() const { return allocations().load(); }
};

}  // namespace updraft::testing
