#include "foresight/rt/triple_buffer.hpp"

#include "alloc_counter.hpp"

#include <gtest/gtest.h>

#include <array>
#include <thread>

namespace foresight::rt {
namespace {

TEST(TripleBuffer, ReaderGetsTheNewestValueOnce) {
  TripleBuffer<int> buffer(-1);
  EXPECT_FALSE(buffer.Update());
  EXPECT_EQ(buffer.Front(), -1);
  buffer.Write(1);
  buffer.Write(2);
  buffer.Write(3);
  EXPECT_TRUE(buffer.Update());
  EXPECT_EQ(buffer.Front(), 3);  // 1 and 2 were overwritten: latest value wins
  EXPECT_FALSE(buffer.Update());
  EXPECT_EQ(buffer.Front(), 3);
  buffer.Back() = 4;  // filled but not published: invisible
  EXPECT_FALSE(buffer.Update());
  buffer.Publish();
  EXPECT_EQ(buffer.Read(), 4);
}

TEST(TripleBuffer, NeitherSideAllocates) {
  TripleBuffer<std::array<double, 64>> buffer;
  const testing::AllocationGuard guard;
  for (int i = 0; i < 1000; ++i) {
    buffer.Back()[0] = i;
    buffer.Publish();
    buffer.Update();
  }
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_EQ(buffer.Front()[0], 999.0);
}

// A value whose fields must always agree: a torn read shows as a mismatch.
struct Stamped {
  std::int64_t sequence = 0;
  std::array<std::int64_t, 15> copies{};
};

TEST(TripleBuffer, ConcurrentReaderNeverSeesATornOrOlderValue) {
  TripleBuffer<Stamped> buffer;
  constexpr std::int64_t kValues = 200000;
  std::thread writer([&] {
    for (std::int64_t v = 1; v <= kValues; ++v) {
      Stamped& s = buffer.Back();
      s.sequence = v;
      s.copies.fill(v);
      buffer.Publish();
    }
  });
  std::int64_t last = 0, torn = 0, backwards = 0, seen = 0;
  while (last < kValues) {
    if (!buffer.Update()) continue;
    const Stamped& s = buffer.Front();
    for (std::int64_t c : s.copies) torn += c != s.sequence ? 1 : 0;
    backwards += s.sequence < last ? 1 : 0;
    last = s.sequence;
    ++seen;
  }
  writer.join();
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(backwards, 0);
  EXPECT_GT(seen, 0);
}

}  // namespace
}  // namespace foresight::rt
