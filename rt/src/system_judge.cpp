// JudgeSystem: the verdict on each fact of the machine, for the controller's configuration.
#include "foresight/rt/system_check.hpp"

#include <algorithm>
#include <cstring>
#include <sstream>

namespace foresight::rt {
namespace {

using Verdict = CheckRow::Verdict;

std::string Limit(std::uint64_t v, std::uint64_t unit, const char* suffix) {
  return v == kUnlimited ? "unlimited" : std::to_string(v / unit) + suffix;
}

std::string CpuList(const std::vector<int>& cpus) {
  std::string s;
  for (int c : cpus) {
    if (!s.empty()) s += ',';
    s += std::to_string(c);
  }
  return s.empty() ? "none" : s;
}

CheckRow Fifo(const SystemFacts& f, const RealtimeOptions& rt) {
  const std::string asked = "SCHED_FIFO " + std::to_string(rt.fifo_priority);
  if (rt.fifo_priority == 0)
    return {"SCHED_FIFO", "not asked (cycle.fifo_priority 0)", Verdict::kWarn, "set cycle.fifo_priority"};
  const std::string limits =
      "RLIMIT_RTPRIO " + Limit(f.rtprio_soft, 1, "") + ", CAP_SYS_NICE " + (f.cap_sys_nice ? "yes" : "no");
  if (f.fifo_probe_errno == 0) return {asked, "granted (" + limits + ")", Verdict::kOk, ""};
  return {asked, std::string("refused: ") + std::strerror(f.fifo_probe_errno) + " (" + limits + ")", Verdict::kFail,
          "AmbientCapabilities=CAP_SYS_NICE or LimitRTPRIO=" + std::to_string(rt.fifo_priority) + " in the service"};
}

CheckRow Throttling(const SystemFacts& f) {
  if (!f.rt_runtime_us || !f.rt_period_us)
    return {"RT throttling", "unknown (sched_rt_* unreadable)", Verdict::kInfo, ""};
  if (*f.rt_runtime_us < 0) return {"RT throttling", "off (sched_rt_runtime_us -1)", Verdict::kOk, ""};
  const std::string found = std::to_string(*f.rt_runtime_us) + " of every " + std::to_string(*f.rt_period_us) + " us";
  return {
      "RT throttling", found, Verdict::kWarn,
      "real-time threads stop for the rest of each period once over budget; sysctl kernel.sched_rt_runtime_us=-1 on a "
      "dedicated controller"};
}

CheckRow GroupSched(const SystemFacts& f) {
  if (!f.rt_group_sched) return {"RT group scheduling", "unknown (no kernel config readable)", Verdict::kInfo, ""};
  if (!*f.rt_group_sched) return {"RT group scheduling", "not built in", Verdict::kOk, ""};
  return {"RT group scheduling", "CONFIG_RT_GROUP_SCHED=y", Verdict::kWarn,
          "a cgroup without cpu.rt_runtime_us budget refuses SCHED_FIFO: give the service's cgroup a budget"};
}

CheckRow Preemption(const SystemFacts& f) {
  const std::string& v = f.kernel_version;
  std::string model = f.kernel_realtime || v.find("PREEMPT_RT") != std::string::npos ? "PREEMPT_RT"
                      : v.find("PREEMPT_DYNAMIC") != std::string::npos               ? "PREEMPT_DYNAMIC"
                      : v.find("PREEMPT") != std::string::npos                       ? "PREEMPT"
                                                                                     : "voluntary or none";
  if (!f.preempt_mode.empty()) model += " (" + f.preempt_mode + ")";
  if (model.rfind("PREEMPT_RT", 0) == 0) return {"kernel preemption", model, Verdict::kOk, ""};
  return {"kernel preemption", model, Verdict::kWarn,
          "Debian's linux-image-rt-<arch> kernel bounds cycle latency best"};
}

CheckRow Memlock(const SystemFacts& f, const RealtimeOptions& rt) {
  const std::string found =
      "RLIMIT_MEMLOCK " + Limit(f.memlock_soft_bytes, 1024, " KiB") + ", CAP_IPC_LOCK " +
      (f.cap_ipc_lock ? "yes" : "no") + ", mlockall " +
      (f.mlockall_probe_errno == 0 ? "granted" : std::string("refused: ") + std::strerror(f.mlockall_probe_errno));
  if (!rt.lock_memory)
    return {"memlock", found + "; not asked (cycle.lock_memory false)", Verdict::kWarn, "set cycle.lock_memory"};
  if (f.mlockall_probe_errno != 0) {
    return {"memlock", found, Verdict::kFail,
            "this machine refuses mlockall (a container's seccomp profile or a security module?)"};
  }
  if (f.cap_ipc_lock || f.memlock_soft_bytes == kUnlimited) return {"memlock", found, Verdict::kOk, ""};
  return {"memlock", found, Verdict::kFail,
          "mlockall of the whole process needs LimitMEMLOCK=infinity or CAP_IPC_LOCK"};
}

CheckRow Cpus(const SystemFacts& f, const RealtimeOptions& rt) {
  const std::string found = std::to_string(f.online_cpus) + " online, this process may use " + CpuList(f.allowed_cpus);
  if (rt.cpu >= 0 && std::find(f.allowed_cpus.begin(), f.allowed_cpus.end(), rt.cpu) == f.allowed_cpus.end()) {
    return {"CPUs", found, Verdict::kFail, "cycle.cpu " + std::to_string(rt.cpu) + " is not among them"};
  }
  if (f.online_cpus < 2) return {"CPUs", found, Verdict::kWarn, "the planner shares the only CPU with the cycle"};
  return {"CPUs", found + (rt.cpu >= 0 ? "; cycle on " + std::to_string(rt.cpu) : ""), Verdict::kOk, ""};
}

CheckRow Isolation(const SystemFacts& f, const RealtimeOptions& rt) {
  const std::string found = "isolcpus " + (f.isolated_cpus.empty() ? std::string("none") : f.isolated_cpus) +
                            ", nohz_full " + (f.nohz_full_cpus.empty() ? std::string("none") : f.nohz_full_cpus);
  if (f.isolated_cpus.empty()) {
    return {"CPU isolation", found, Verdict::kInfo,
            rt.cpu >= 0 ? "isolcpus=" + std::to_string(rt.cpu) + " nohz_full=" + std::to_string(rt.cpu) +
                              " keeps other work off the cycle's CPU"
                        : "pin the cycle (cycle.cpu) and isolate that CPU"};
  }
  return {"CPU isolation", found, Verdict::kOk, ""};
}

CheckRow ClockSource(const SystemFacts& f) {
  const std::string found =
      f.clocksource.empty() ? "unknown" : f.clocksource + " (available: " + f.available_clocksources + ")";
  // Clock sources read in user space through the vDSO (no system call per read).
  if (f.clocksource == "tsc" || f.clocksource == "arch_sys_counter" || f.clocksource == "kvm-clock") {
    return {"clock source", found, Verdict::kOk, ""};
  }
  return {"clock source", found, Verdict::kWarn,
          "a slow clock source (hpet, acpi_pm) costs microseconds per clock read"};
}

CheckRow Can(const SystemFacts& f, const std::string& wanted) {
  std::string found;
  const CanInterfaceFacts* configured = nullptr;
  for (const CanInterfaceFacts& c : f.can_interfaces) {
    if (!found.empty()) found += ", ";
    found += c.name + " (" + (c.kind.empty() ? std::string("?") : c.kind) + (c.up ? ", up" : ", down");
    if (c.bitrate_bit_s) found += ", " + std::to_string(*c.bitrate_bit_s / 1000) + " kbit/s";
    found += ")";
    if (c.name == wanted) configured = &c;
  }
  if (found.empty()) found = "none";
  const std::string item = "CAN (" + wanted + ")";
  if (configured == nullptr)
    return {item, found, Verdict::kFail, wanted + " absent: systemd-networkd [CAN] BitRate= (docs/install.md)"};
  if (!configured->up) return {item, found, Verdict::kFail, "bring " + wanted + " up (networkctl up " + wanted + ")"};
  return {item, found, Verdict::kOk, ""};
}

}  // namespace

const char* VerdictName(CheckRow::Verdict v) {
  switch (v) {
    case Verdict::kOk:
      return "ok";
    case Verdict::kWarn:
      return "warn";
    case Verdict::kFail:
      return "FAIL";
    case Verdict::kInfo:
      return "info";
  }
  return "?";
}

std::vector<CheckRow> JudgeSystem(const SystemFacts& f, const RealtimeOptions& rt, const std::string& can_interface) {
  std::vector<CheckRow> rows = {Fifo(f, rt),    Throttling(f), GroupSched(f),    Preemption(f),
                                Memlock(f, rt), Cpus(f, rt),   Isolation(f, rt), ClockSource(f)};
  if (!can_interface.empty()) rows.push_back(Can(f, can_interface));
  return rows;
}

std::string FormatCheckTable(const std::vector<CheckRow>& rows) {
  std::size_t item_width = 4, found_width = 5;
  for (const CheckRow& r : rows) {
    item_width = std::max(item_width, r.item.size());
    found_width = std::max(found_width, r.found.size());
  }
  std::ostringstream out;
  auto line = [&](const std::string& item, const std::string& verdict, const std::string& found,
                  const std::string& advice) {
    out << item << std::string(item_width - item.size() + 2, ' ') << verdict << std::string(6 - verdict.size(), ' ')
        << found;
    if (!advice.empty()) out << std::string(found_width - found.size() + 2, ' ') << advice;
    out << '\n';
  };
  line("check", "", "found", "to do");  // the verdict column has no heading
  for (const CheckRow& r : rows) line(r.item, VerdictName(r.verdict), r.found, r.advice);
  return out.str();
}

}  // namespace foresight::rt
