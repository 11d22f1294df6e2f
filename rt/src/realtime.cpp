#include "foresight/rt/realtime.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <alloca.h>
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace foresight::rt {
namespace {

std::string Reason(int err) { return std::string(std::strerror(err)); }

// Touches `bytes` of stack below the caller so that the pages are mapped before the cycle runs.
[[gnu::noinline]] void PrefaultStack(std::size_t bytes) {
  auto* p = static_cast<volatile unsigned char*>(alloca(bytes));
  const long page = sysconf(_SC_PAGESIZE);
  for (std::size_t i = 0; i < bytes; i += static_cast<std::size_t>(page > 0 ? page : 4096)) p[i] = 0;
}

}  // namespace

void ValidateRealtimeOptions(const RealtimeOptions& o) {
  if (o.fifo_priority < 0 || o.fifo_priority > 99) {
    throw std::invalid_argument("real-time options: fifo_priority must be in 0-99 (0: normal scheduling), got " +
                                std::to_string(o.fifo_priority));
  }
  if (o.cpu < -1)
    throw std::invalid_argument("real-time options: cpu must be -1 (any) or a CPU index, got " + std::to_string(o.cpu));
  if (o.prefault_stack_bytes > (8u << 20)) {
    throw std::invalid_argument("real-time options: prefault_stack_bytes must be at most 8 MiB, got " +
                                std::to_string(o.prefault_stack_bytes));
  }
}

RealtimeReport LockProcessMemory() {
  RealtimeReport r;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r.memory_locked = true;
  } else {
    r.warnings.push_back("mlockall refused (" + Reason(errno) +
                         "): memory is not locked and a page fault may delay a cycle; raise the memlock limit "
                         "(ulimit -l unlimited, or LimitMEMLOCK=infinity in the service)");
  }
  for (std::string& w : KeepFreedMemoryInProcess()) r.warnings.push_back(std::move(w));
  return r;
}

std::vector<std::string> KeepFreedMemoryInProcess() {
  struct Setting {
    int param, value;
    const char* what;
  };
  static constexpr Setting kSettings[] = {{M_TRIM_THRESHOLD, -1, "M_TRIM_THRESHOLD=-1 (no trimming)"},
                                          {M_MMAP_MAX, 0, "M_MMAP_MAX=0 (no mmap'ed blocks)"},
                                          {M_ARENA_MAX, 1, "M_ARENA_MAX=1 (one arena)"}};
  std::vector<std::string> refused;
  for (const Setting& s : kSettings) {
    if (mallopt(s.param, s.value) != 1) refused.push_back(std::string("malloc refused ") + s.what);
  }
  return refused;
}

std::vector<int> PlannerCpus(int cycle_cpu, const std::vector<int>& allowed, int online) {
  // A cycle that cannot be on one of these CPUs is not pinned: nothing to keep the planner from.
  const bool cycle_pinned = std::find(allowed.begin(), allowed.end(), cycle_cpu) != allowed.end();
  std::vector<int> cpus;
  if (online <= 2 || !cycle_pinned) return cpus;
  for (int c : allowed) {
    if (c != cycle_cpu) cpus.push_back(c);
  }
  return cpus;
}

int OnlineCpus() { return static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)); }

std::vector<int> AllowedCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> allowed;
  if (sched_getaffinity(0, sizeof set, &set) != 0) return allowed;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(static_cast<std::size_t>(c), &set)) allowed.push_back(c);
  }
  return allowed;
}

std::vector<int> PlannerCpus(int cycle_cpu) { return PlannerCpus(cycle_cpu, AllowedCpus(), OnlineCpus()); }

RealtimeReport ApplyToThisThread(const RealtimeOptions& o) {
  ValidateRealtimeOptions(o);
  RealtimeReport r;
  if (o.fifo_priority > 0) {
    sched_param p{};
    p.sched_priority = o.fifo_priority;
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    if (err == 0) {
      r.fifo = true;
    } else {
      r.warnings.push_back("SCHED_FIFO priority " + std::to_string(o.fifo_priority) + " refused (" + Reason(err) +
                           "): the cycle runs under the normal scheduler; grant CAP_SYS_NICE or an rtprio limit "
                           "(ulimit -r 99, or LimitRTPRIO=99 in the service)");
    }
  }
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(o.cpu), &set);
    const int err = o.cpu < CPU_SETSIZE ? pthread_setaffinity_np(pthread_self(), sizeof set, &set) : EINVAL;
    if (err == 0) {
      r.pinned = true;
    } else {
      r.warnings.push_back("pinning to CPU " + std::to_string(o.cpu) + " refused (" + Reason(err) +
                           "): the thread may run on any CPU; choose one that exists and is allowed (nproc, taskset)");
    }
  }
  if (o.prefault_stack_bytes > 0) PrefaultStack(o.prefault_stack_bytes);
  return r;
}

}  // namespace foresight::rt
