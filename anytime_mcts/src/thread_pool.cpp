#include "foresight/anytime_mcts/thread_pool.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cassert>
#include <cstring>
#include <iterator>

namespace foresight::anytime_mcts {
namespace {

// Pins the calling thread to `cpus`: "" when done, else why not.
std::string PinThisThread(const std::vector<int>& cpus) {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int c : cpus) {
    if (c < 0 || c >= CPU_SETSIZE) return "no such CPU: " + std::to_string(c);
    CPU_SET(static_cast<std::size_t>(c), &set);
  }
  const int err = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  return err == 0 ? "" : std::strerror(err);
}

// The CPUs the calling thread may run on.
std::vector<int> ThisThreadCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (pthread_getaffinity_np(pthread_self(), sizeof set, &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(static_cast<std::size_t>(c), &set)) cpus.push_back(c);
  }
  return cpus;
}

}  // namespace

std::string CpuList(const std::vector<int>& cpus) {
  std::string s;
  for (int c : cpus) {
    if (!s.empty()) s += ',';
    s += std::to_string(c);
  }
  return s;
}

ThreadPool::ThreadPool(int threads, std::vector<int> cpus) {
  affinity_.asked = std::move(cpus);
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this, i] { WorkerLoop(i); });
  // Placement is reported once every worker has placed itself.
  std::unique_lock<std::mutex> lock(mutex_);
  placed_cv_.wait(lock, [this] { return placed_ == static_cast<int>(workers_.size()); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::PlaceThisWorker() {
  // Pinned from inside, and read back from inside: what the search threads really get.
  const std::string refused = affinity_.asked.empty() ? "" : PinThisThread(affinity_.asked);
  const std::vector<int> cpus = ThisThreadCpus();
  std::lock_guard<std::mutex> lock(mutex_);
  if (!affinity_.asked.empty() && refused.empty()) ++affinity_.pinned;
  if (!refused.empty() && affinity_.warning.empty()) {
    affinity_.warning = "planner worker threads: pinning to CPUs " + CpuList(affinity_.asked) + " refused (" + refused +
                        "): they run on any CPU; choose CPUs that exist and are allowed (nproc, taskset)";
  }
  std::vector<int> all;
  std::set_union(affinity_.effective.begin(), affinity_.effective.end(), cpus.begin(), cpus.end(),
                 std::back_inserter(all));
  affinity_.effective = std::move(all);
  ++placed_;
  placed_cv_.notify_all();
}

void ThreadPool::RunErased(int n, Trampoline fn, void* job) {
  assert(n >= 1 && n <= size());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fn_ = fn;
    job_ = job;
    active_ = n - 1;
    remaining_ = n - 1;
    ++generation_;
  }
  start_cv_.notify_all();
  fn(job, 0);
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [this] { return remaining_ == 0; });
  job_ = nullptr;
}

void ThreadPool::WorkerLoop(int index) {
  PlaceThisWorker();
  std::uint64_t seen = 0;
  for (;;) {
    Trampoline fn = nullptr;
    void* job = nullptr;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
      if (index > active_) continue;  // not needed for this job
      fn = fn_;
      job = job_;
    }
    fn(job, index);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --remaining_;
    }
    done_cv_.notify_one();
  }
}

}  // namespace foresight::anytime_mcts
