// A persistent pool: worker threads are created once and reused for every decision, so a
// search never pays for thread creation. Run() executes a job on the caller plus up to
// size()-1 workers and returns when all have finished. Not reentrant; one Run at a time.
//
// Placement: given a CPU set, each worker pins itself to it when it starts (best effort: a
// refusal leaves it where it is and says why in affinity().warning, once). The caller's share
// of a job runs wherever the caller runs.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace foresight::anytime_mcts {

// Where the worker threads run, as each read it from inside itself once it had started.
struct WorkerAffinity {
  std::vector<int> asked;      // the CPU set asked for; empty: any CPU
  int pinned = 0;              // workers pinned to it
  std::vector<int> effective;  // every CPU some worker may run on (ascending)
  std::string warning;         // the first refusal, ready to print; empty when none
};

// "0,2,3": a CPU set as taskset -c takes it.
std::string CpuList(const std::vector<int>& cpus);

class ThreadPool {
 public:
  // threads >= 1 (the caller counts as one); `cpus`: the workers' CPU set (empty: any CPU).
  // Returns once every worker has started and placed itself.
  explicit ThreadPool(int threads, std::vector<int> cpus = {});
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }
  const WorkerAffinity& affinity() const { return affinity_; }

  // Calls job(i) for i in [0, n) concurrently, i = 0 on the calling thread; n <= size().
  // The job must not throw and must outlive the call. Waiting uses a condition variable (no
  // spinning); nothing is allocated.
  template <class Job>
  void Run(int n, Job& job) {
    RunErased(
        n, [](void* j, int i) { (*static_cast<Job*>(j))(i); }, &job);
  }

 private:
  using Trampoline = void (*)(void*, int);
  void RunErased(int n, Trampoline fn, void* job);
  void WorkerLoop(int index);
  void PlaceThisWorker();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_, placed_cv_;
  Trampoline fn_ = nullptr;
  void* job_ = nullptr;
  int active_ = 0;     // workers taking part in the current job
  int remaining_ = 0;  // workers not finished with it
  int placed_ = 0;     // workers that have placed themselves (PlaceThisWorker)
  std::uint64_t generation_ = 0;
  bool stopping_ = false;
  WorkerAffinity affinity_;
};

}  // namespace foresight::anytime_mcts
