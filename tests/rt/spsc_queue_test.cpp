#include "foresight/rt/spsc_queue.hpp"

#include "alloc_counter.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace foresight::rt {
namespace {

TEST(SpscQueue, FifoOrderAndAFullQueueRefusesAndCounts) {
  SpscQueue<int> queue(4);
  int pushed = 0;
  while (queue.TryPush(pushed)) ++pushed;
  EXPECT_GE(pushed, 4);  // at least the capacity asked for
  EXPECT_EQ(queue.dropped(), 1u);
  for (int i = 0; i < pushed; ++i) {
    int v = -1;
    ASSERT_TRUE(queue.TryPop(&v));
    EXPECT_EQ(v, i);
  }
  int v = -1;
  EXPECT_FALSE(queue.TryPop(&v));
}

TEST(SpscQueue, PushAndPopAllocateNothing) {
  SpscQueue<std::int64_t> queue(64);
  const testing::AllocationGuard guard;
  for (std::int64_t i = 0; i < 10000; ++i) {
    queue.TryPush(i);
    std::int64_t v;
    queue.TryPop(&v);
  }
  for (int i = 0; i < 1000; ++i) queue.TryPush(i);  // into a full queue too
  EXPECT_EQ(guard.count(), 0u);
}

TEST(SpscQueue, ConcurrentProducerAndConsumerLoseNothingThatWasAccepted) {
  SpscQueue<std::int64_t> queue(128);
  constexpr std::int64_t kValues = 200000;
  std::thread producer([&] {
    for (std::int64_t v = 0; v < kValues;) {
      if (queue.TryPush(v)) ++v;
    }
  });
  std::int64_t expected = 0, out_of_order = 0;
  while (expected < kValues) {
    std::int64_t v;
    if (!queue.TryPop(&v)) continue;
    out_of_order += v != expected ? 1 : 0;
    expected = v + 1;
  }
  producer.join();
  EXPECT_EQ(out_of_order, 0);
}

}  // namespace
}  // namespace foresight::rt
