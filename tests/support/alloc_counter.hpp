// Counts heap allocations for "warm up once, then the second call must not allocate" tests. It
// sees every allocation through malloc, calloc, realloc and the aligned allocators (so operator
// new, which calls malloc, too): linking foresight::test_support interposes them, or, in the
// sanitizer builds, installs the sanitizer's allocation hook. Counts are per thread, so a test
// can count a worker thread's allocations on that thread.
#pragma once

#include <cstdint>

namespace foresight::testing {

// Allocations made by the calling thread since it started.
std::uint64_t ThreadAllocationCount();
// Allocations made by every thread of the process (for work spread over a thread pool).
std::uint64_t ProcessAllocationCount();

// Counts this thread's allocations from construction on.
class AllocationGuard {
 public:
  AllocationGuard() : start_(ThreadAllocationCount()) {}
  std::uint64_t count() const { return ThreadAllocationCount() - start_; }

 private:
  std::uint64_t start_;
};

// Counts every thread's allocations from construction on.
class ProcessAllocationGuard {
 public:
  ProcessAllocationGuard() : start_(ProcessAllocationCount()) {}
  std::uint64_t count() const { return ProcessAllocationCount() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace foresight::testing
