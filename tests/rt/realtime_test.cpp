#include "foresight/rt/realtime.hpp"

#include <gtest/gtest.h>
#include <malloc.h>

#include <cstdlib>

namespace foresight::rt {
namespace {

TEST(PlannerCpus, WithMoreThanTwoCpusThePlannerGetsEveryAllowedOneButTheCycles) {
  EXPECT_EQ(PlannerCpus(1, {0, 1, 2, 3}, 4), (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(PlannerCpus(3, {1, 2, 3}, 8), (std::vector<int>{1, 2}));  // only what the process may use
}

TEST(PlannerCpus, OnTwoCpusOrAnUnpinnedCycleThePlannerIsLeftAlone) {
  EXPECT_TRUE(PlannerCpus(1, {0, 1}, 2).empty());  // the cycle, at its priority, preempts it
  EXPECT_TRUE(PlannerCpus(0, {0}, 1).empty());
  EXPECT_TRUE(PlannerCpus(-1, {0, 1, 2, 3}, 4).empty());  // the cycle may run anywhere
  EXPECT_TRUE(PlannerCpus(1, {1}, 4).empty());            // nothing left beside the cycle's CPU
  EXPECT_TRUE(PlannerCpus(5, {0, 1, 2}, 3).empty());      // a cycle CPU this process may not use
}

TEST(KeepFreedMemoryInProcess, ABlockAboveMmapsThresholdComesFromTheHeapAndStaysThere) {
#ifdef FORESIGHT_SANITIZER_ALLOCATOR
  GTEST_SKIP() << "the sanitizer's allocator ignores mallopt";
#else
  ASSERT_TRUE(KeepFreedMemoryInProcess().empty());
  const std::size_t mmapped_before = mallinfo2().hblkhd;
  constexpr std::size_t kBlockBytes = 4u << 20;  // far above glibc's default mmap threshold (128 KiB)
  void* block = std::malloc(kBlockBytes);
  ASSERT_NE(block, nullptr);
  EXPECT_EQ(mallinfo2().hblkhd, mmapped_before);  // not an mmap'ed block
  const std::size_t heap_before_free = mallinfo2().arena;
  std::free(block);
  EXPECT_EQ(mallinfo2().arena, heap_before_free);  // not trimmed: the pages stay for reuse
#endif
}

}  // namespace
}  // namespace foresight::rt
