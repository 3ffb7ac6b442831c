// The counting allocator of allocation_count.hpp, and a check that it counts.

#include "control/allocation_count.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

namespace updraft::testing {

std::atomic<bool>& counting() {
  static std::atomic<bool> on{false};
  return on;
}

std::atomic<long>& allocations() {
  static std::atomic<long> n{0};
  return n;
}

}  // namespace updraft::testing

#ifdef UPDRAFT_COUNT_ALLOCATIONS
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* malloc(std::size_t n) {
  if (updraft::testing::counting().load(std::memory_order_relaxed)) {
    updraft::testing::allocations().fetch_add(1);
  }
  return __libc_malloc(n);
}
void* operator new(std::size_t n) {
  if (updraft::testing::counting().load(std::memory_order_relaxed)) {
    updraft::testing::allocations().fetch_add(1);
  }
  void* p = __libc_malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace updraft::testing {
namespace {

TEST(AllocationCount, CountsMallocAndNew) {
#ifndef UPDRAFT_COUNT_ALLOCATIONS
  GTEST_SKIP() << "allocation counting needs glibc without AddressSanitizer";
#else
  long n = 0;
  {
    CountAllocations scope;
    auto a = std::make_unique<std::vector<double>>(100);
    void* volatile p = std::malloc(64);
    std::free(p);
    n = scope.count();
  }
  EXPECT_EQ(n, 3);  // the vector object, its buffer and the malloc
#endif
}

}  // namespace
}  // namespace updraft::testing
