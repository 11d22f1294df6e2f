// foresight run --check-system: what the controller would get on this machine, in one table —
// SCHED_FIFO, RT throttling and group scheduling, the kernel's preemption model, the memlock
// limit, CPUs, isolcpus / nohz_full, the clock source and the CAN interfaces. Facts are gathered
// from the live system (GatherSystemFacts) and judged by a pure function (JudgeSystem), so the
// judgement is tested on made-up machines. Configure-time only: allocates, reads files.
#pragma once

#include "foresight/rt/realtime.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace foresight::rt {

// One CAN network interface as the kernel reports it.
struct CanInterfaceFacts {
  std::string name;                            // "can0"
  std::string kind;                            // rtnetlink link kind: "can", "vcan", "" when unknown
  bool up = false;                             // IFF_UP
  std::optional<std::uint32_t> bitrate_bit_s;  // from IFLA_CAN_BITTIMING; none for vcan or when down
};

struct SystemFacts {
  int fifo_probe_errno = 0;                        // a thread asking SCHED_FIFO at the configured priority: 0 granted
  std::uint64_t rtprio_soft = 0, rtprio_hard = 0;  // RLIMIT_RTPRIO
  std::uint64_t memlock_soft_bytes = 0, memlock_hard_bytes = 0;  // RLIMIT_MEMLOCK (kUnlimited: none)
  int mlockall_probe_errno = 0;                                  // mlockall(MCL_CURRENT) tried, then undone: 0 granted
  bool cap_sys_nice = false, cap_ipc_lock = false;               // effective capabilities
  std::optional<std::int64_t> rt_runtime_us, rt_period_us;       // /proc/sys/kernel/sched_rt_*; -1: no throttling
  std::optional<bool> rt_group_sched;  // CONFIG_RT_GROUP_SCHED, when the kernel config is readable
  std::string kernel_version;          // uname -v ("... SMP PREEMPT_DYNAMIC ...")
  bool kernel_realtime = false;        // /sys/kernel/realtime == 1 (PREEMPT_RT)
  std::string preempt_mode;            // /sys/kernel/debug/sched/preempt when readable ("(none) voluntary ...")
  int online_cpus = 0;
  std::vector<int> allowed_cpus;              // this process's affinity
  std::string isolated_cpus, nohz_full_cpus;  // /sys/devices/system/cpu/{isolated,nohz_full}
  std::string clocksource, available_clocksources;
  std::vector<CanInterfaceFacts> can_interfaces;
};
inline constexpr std::uint64_t kUnlimited = ~std::uint64_t{0};

struct CheckRow {
  enum class Verdict : std::uint8_t { kOk, kWarn, kFail, kInfo };
  std::string item;   // "SCHED_FIFO"
  std::string found;  // what this machine has
  Verdict verdict = Verdict::kInfo;
  std::string advice;  // what to change, when not ok
};
const char* VerdictName(CheckRow::Verdict v);  // "ok", "warn", "FAIL", "info"

// The live system; `fifo_priority` is what the probe thread asks for.
SystemFacts GatherSystemFacts(int fifo_priority);

// The table for a controller configured with `realtime` on CAN interface `can_interface`.
std::vector<CheckRow> JudgeSystem(const SystemFacts& facts, const RealtimeOptions& realtime,
                                  const std::string& can_interface);

// The rows as a fixed-width table, one line each.
std::string FormatCheckTable(const std::vector<CheckRow>& rows);

}  // namespace foresight::rt
