// Counts heap allocations made through global operator new, for "warm up once, then the second
// call must not allocate" tests. Linking foresight::test_support replaces operator new/delete.
#pragma once

#include <cstdint>

namespace foresight::testing {

// Allocations made by the calling thread since it started.
std::uint64_t ThreadAllocationCount();

// Counts this thread's allocations over its lifetime.
class AllocationGuard {
 public:
  AllocationGuard() : start_(ThreadAllocationCount()) {}
  std::uint64_t count() const { return ThreadAllocationCount() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace foresight::testing
