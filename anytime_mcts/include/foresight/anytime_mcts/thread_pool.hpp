// A persistent pool: worker threads are created once and reused for every decision, so a
// search never pays for thread creation. Run() executes a job on the caller plus up to
// size()-1 workers and returns when all have finished. Not reentrant; one Run at a time.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace foresight::anytime_mcts {

class ThreadPool {
 public:
  // threads >= 1 (the caller counts as one).
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  // Calls job(i) for i in [0, n) concurrently, i = 0 on the calling thread; n <= size().
  // The job must not throw and must outlive the call. Waiting uses a condition variable (no
  // spinning); nothing is allocated.
  template <class Job>
  void Run(int n, Job& job) {
    RunErased(n, [](void* j, int i) { (*static_cast<Job*>(j))(i); }, &job);
  }

 private:
  using Trampoline = void (*)(void*, int);
  void RunErased(int n, Trampoline fn, void* job);
  void WorkerLoop(int index);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  Trampoline fn_ = nullptr;
  void* job_ = nullptr;
  int active_ = 0;        // workers taking part in the current job
  int remaining_ = 0;     // workers not finished with it
  std::uint64_t generation_ = 0;
  bool stopping_ = false;
};

}  // namespace foresight::anytime_mcts
