#include "foresight/anytime_mcts/thread_pool.hpp"

#include <gtest/gtest.h>

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <array>

namespace foresight::anytime_mcts {
namespace {

// The CPUs the calling thread may run on.
std::vector<int> ThisThreadCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  EXPECT_EQ(pthread_getaffinity_np(pthread_self(), sizeof set, &set), 0);
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  }
  return cpus;
}

TEST(ThreadPool, WorkersGivenACpuSetRunOnlyThereAwayFromTheCyclesCpu) {
  const std::vector<int> allowed = ThisThreadCpus();
  if (allowed.size() < 2) GTEST_SKIP() << "a single CPU: there is no other CPU to keep the workers on";
  // The cycle's CPU: the first this process may use; the workers get every other one.
  const int cycle_cpu = allowed.front();
  const std::vector<int> others(allowed.begin() + 1, allowed.end());
  ThreadPool pool(3, others);
  std::array<std::vector<int>, 3> seen;
  auto job = [&](int i) { seen[static_cast<std::size_t>(i)] = ThisThreadCpus(); };
  pool.Run(3, job);
  for (int i = 1; i < 3; ++i) {
    const std::vector<int>& cpus = seen[static_cast<std::size_t>(i)];
    EXPECT_EQ(cpus, others) << "worker " << i;
    EXPECT_EQ(std::count(cpus.begin(), cpus.end(), cycle_cpu), 0) << "worker " << i;
  }
  // The caller's own share of the job stays where the caller is.
  EXPECT_EQ(seen[0], allowed);
  EXPECT_EQ(pool.affinity().pinned, 2);
  EXPECT_EQ(pool.affinity().effective, others);
  EXPECT_TRUE(pool.affinity().warning.empty()) << pool.affinity().warning;
}

TEST(ThreadPool, ARefusedCpuSetGivesOneWarningAndTheWorkersStillRun) {
  for (const int cpu : {CPU_SETSIZE - 1, CPU_SETSIZE + 7, -2}) {
    ThreadPool pool(3, {cpu});
    int ran = 0;
    std::array<int, 3> done{};
    auto job = [&](int i) { done[static_cast<std::size_t>(i)] = 1; };
    pool.Run(3, job);
    for (int d : done) ran += d;
    EXPECT_EQ(ran, 3) << cpu;
    EXPECT_EQ(pool.affinity().pinned, 0) << cpu;
    const std::string& w = pool.affinity().warning;
    EXPECT_EQ(w.rfind("planner worker threads: pinning to CPUs " + std::to_string(cpu) + " refused (", 0), 0u) << w;
    EXPECT_NE(w.find("they run on any CPU"), std::string::npos) << w;
  }
}

TEST(ThreadPool, WithoutACpuSetTheWorkersAreLeftWhereTheyStarted) {
  ThreadPool pool(2);
  EXPECT_EQ(pool.affinity().pinned, 0);
  EXPECT_TRUE(pool.affinity().warning.empty());
  EXPECT_EQ(pool.affinity().effective, ThisThreadCpus());
}

}  // namespace
}  // namespace foresight::anytime_mcts
