#include "foresight/anytime_mcts/thread_pool.hpp"

#include <cassert>

namespace foresight::anytime_mcts {

ThreadPool::ThreadPool(int threads) {
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this, i] { WorkerLoop(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& t : workers_) t.join();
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
