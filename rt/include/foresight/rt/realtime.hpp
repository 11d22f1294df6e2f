// Best-effort real-time settings, as the cycle thread asks for them: SCHED_FIFO at a priority, a
// CPU to run on, the process's memory locked and malloc kept from returning memory to the kernel,
// and a prefaulted stack. Each refusal (no CAP_SYS_NICE or rtprio limit, no memlock limit, a CPU
// that does not exist) is reported once as a warning saying what was refused, why, and what to
// grant; nothing here fails the caller. Configure-time calls: they may allocate (the warnings).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace foresight::rt {

struct RealtimeOptions {
  int fifo_priority = 80;   // 1-99; 0 keeps the normal scheduler
  int cpu = -1;             // pin the thread to this CPU; -1: any
  bool lock_memory = true;  // mlockall(MCL_CURRENT | MCL_FUTURE) and mallopt
  std::size_t prefault_stack_bytes = 256 * 1024;
};

struct RealtimeReport {
  bool fifo = false;                  // SCHED_FIFO granted at the asked priority
  bool pinned = false;                // affinity set
  bool memory_locked = false;         // mlockall succeeded
  std::vector<std::string> warnings;  // one per refusal, ready to print
};

// Throws std::invalid_argument for a priority outside 0-99 or a cpu below -1.
void ValidateRealtimeOptions(const RealtimeOptions& options);

// Locks the process's memory and applies KeepFreedMemoryInProcess, so that pages touched once
// stay resident. Call once, before the real-time threads start.
RealtimeReport LockProcessMemory();

// The deployed controller's malloc policy, with or without locked memory: freed memory is kept
// for reuse (no trimming, no mmap'ed blocks that go back to the kernel) and every thread shares
// one arena, so that resident memory is the high-water mark of the heap and stops growing once
// the first episodes have reached it. One arena costs nothing on the hot paths, which allocate
// nothing after warm-up. Returns a warning for each setting malloc refused (none with glibc).
std::vector<std::string> KeepFreedMemoryInProcess();

// Applies the scheduling, affinity and stack prefault to the calling thread.
RealtimeReport ApplyToThisThread(const RealtimeOptions& options);

// The planner's threads run at normal priority beside the cycle. With more than two CPUs online
// they are kept off the cycle's CPU: PlannerCpus gives every CPU of `allowed` but `cycle_cpu`.
// On two CPUs or fewer, with an unpinned cycle (-1), or with nothing left beside it: empty (any
// CPU; the cycle, at its real-time priority, simply preempts them).
std::vector<int> PlannerCpus(int cycle_cpu, const std::vector<int>& allowed, int online);
// The same on this machine: the CPUs this process may run on, and those online.
std::vector<int> PlannerCpus(int cycle_cpu);
int OnlineCpus();
// The CPUs this process may run on (its affinity); empty when it cannot be read.
std::vector<int> AllowedCpus();

}  // namespace foresight::rt
