#include "foresight/rt/system_check.hpp"

#include <gtest/gtest.h>

#include <cerrno>

namespace foresight::rt {
namespace {

// A machine the controller is happy on: FIFO granted, no throttling, PREEMPT_RT, memory locked,
// the cycle's CPU isolated, TSC, can0 up at 1 Mbit/s.
SystemFacts GoodMachine() {
  SystemFacts f;
  f.rtprio_soft = f.rtprio_hard = 99;
  f.memlock_soft_bytes = f.memlock_hard_bytes = kUnlimited;
  f.rt_runtime_us = -1;
  f.rt_period_us = 1000000;
  f.rt_group_sched = false;
  f.kernel_version = "6.1.0-rt #1 SMP PREEMPT_RT";
  f.online_cpus = 4;
  f.allowed_cpus = {0, 1, 2, 3};
  f.isolated_cpus = std::string("1");
  f.nohz_full_cpus = std::string("1");
  f.clocksource = "tsc";
  f.can_interfaces = {{"can0", "can", true, 1000000}};
  return f;
}

RealtimeOptions Cycle() {
  RealtimeOptions o;
  o.fifo_priority = 80;
  o.cpu = 1;
  return o;
}

const CheckRow& Row(const std::vector<CheckRow>& rows, const std::string& prefix) {
  for (const CheckRow& r : rows) {
    if (r.item.rfind(prefix, 0) == 0) return r;
  }
  ADD_FAILURE() << "no row " << prefix;
  return rows.front();
}

TEST(SystemCheck, AGoodMachinePassesEveryRow) {
  const std::vector<CheckRow> rows = JudgeSystem(GoodMachine(), Cycle(), "can0");
  ASSERT_EQ(rows.size(), 9U);
  for (const CheckRow& r : rows) EXPECT_EQ(r.verdict, CheckRow::Verdict::kOk) << r.item << ": " << r.found;
  EXPECT_NE(Row(rows, "CAN").found.find("can0 (can, up, 1000 kbit/s)"), std::string::npos);
}

TEST(SystemCheck, RefusedFifoFailsAndSaysWhatToGrant) {
  SystemFacts f = GoodMachine();
  f.fifo_probe_errno = EPERM;
  f.rtprio_soft = 0;
  const std::vector<CheckRow> rows = JudgeSystem(f, Cycle(), "can0");
  const CheckRow& r = Row(rows, "SCHED_FIFO");
  EXPECT_EQ(r.verdict, CheckRow::Verdict::kFail);
  EXPECT_NE(r.found.find("RLIMIT_RTPRIO 0"), std::string::npos) << r.found;
  EXPECT_NE(r.advice.find("CAP_SYS_NICE"), std::string::npos) << r.advice;
}

TEST(SystemCheck, ALimitedMemlockWithoutTheCapabilityFails) {
  SystemFacts f = GoodMachine();
  f.memlock_soft_bytes = 8 << 20;
  EXPECT_EQ(Row(JudgeSystem(f, Cycle(), "can0"), "memlock").verdict, CheckRow::Verdict::kFail);
  f.cap_ipc_lock = true;
  EXPECT_EQ(Row(JudgeSystem(f, Cycle(), "can0"), "memlock").verdict, CheckRow::Verdict::kOk);
}

TEST(SystemCheck, AnMlockallRefusedDespiteTheLimitsFails) {
  SystemFacts f = GoodMachine();
  f.mlockall_probe_errno = EPERM;
  const CheckRow r = Row(JudgeSystem(f, Cycle(), "can0"), "memlock");
  EXPECT_EQ(r.verdict, CheckRow::Verdict::kFail);
  EXPECT_NE(r.found.find("mlockall refused: Operation not permitted"), std::string::npos) << r.found;
}

TEST(SystemCheck, ThrottlingGroupSchedulingAndAGenericKernelWarn) {
  SystemFacts f = GoodMachine();
  f.rt_runtime_us = 950000;
  f.rt_group_sched = true;
  f.kernel_version = "6.1.0-18-amd64 #1 SMP PREEMPT_DYNAMIC Debian";
  const std::vector<CheckRow> rows = JudgeSystem(f, Cycle(), "can0");
  EXPECT_EQ(Row(rows, "RT throttling").verdict, CheckRow::Verdict::kWarn);
  EXPECT_EQ(Row(rows, "RT throttling").found, "950000 of every 1000000 us");
  EXPECT_EQ(Row(rows, "RT group").verdict, CheckRow::Verdict::kWarn);
  EXPECT_EQ(Row(rows, "kernel preemption").found, "PREEMPT_DYNAMIC");
  EXPECT_EQ(Row(rows, "kernel preemption").verdict, CheckRow::Verdict::kWarn);
}

TEST(SystemCheck, AMissingOrDownInterfaceFailsAndACpuOutsideTheAffinityFails) {
  SystemFacts f = GoodMachine();
  EXPECT_EQ(Row(JudgeSystem(f, Cycle(), "can1"), "CAN").verdict, CheckRow::Verdict::kFail);
  f.can_interfaces[0].up = false;
  EXPECT_EQ(Row(JudgeSystem(f, Cycle(), "can0"), "CAN").verdict, CheckRow::Verdict::kFail);
  f.allowed_cpus = {0, 2};
  EXPECT_EQ(Row(JudgeSystem(f, Cycle(), "can0"), "CPUs").verdict, CheckRow::Verdict::kFail);
}

TEST(SystemCheck, TheTableHasOneLinePerRowAndTheHeader) {
  const std::vector<CheckRow> rows = JudgeSystem(GoodMachine(), Cycle(), "can0");
  const std::string table = FormatCheckTable(rows);
  EXPECT_EQ(static_cast<std::size_t>(std::count(table.begin(), table.end(), '\n')), rows.size() + 1);
  // Each row's verdict and finding start in the header's columns.
  const std::size_t row = table.find("\nSCHED_FIFO 80 ");
  ASSERT_NE(row, std::string::npos) << table;
  const std::string line = table.substr(row + 1, table.find('\n', row + 1) - row - 1);
  EXPECT_EQ(line.find("granted"), table.find("found")) << table;
  EXPECT_EQ(line.find("ok"), table.find("found") - 6) << table;
}

TEST(SystemCheck, GatheringTheLiveMachineDoesNotThrowAndCountsItsCpus) {
  const SystemFacts f = GatherSystemFacts(1);
  EXPECT_GE(f.online_cpus, 1);
  EXPECT_FALSE(f.allowed_cpus.empty());
  EXPECT_FALSE(f.kernel_version.empty());
}

}  // namespace
}  // namespace foresight::rt
