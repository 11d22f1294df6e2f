#include "foresight/rt/controller.hpp"

namespace foresight::rt {
namespace {

CycleConfig CycleFrom(const ControllerConfig& c) {
  CycleConfig cc;
  cc.period = Nanoseconds(c.devices.bus.CyclePeriodNs());
  cc.realtime = c.realtime;
  return cc;
}

MissionConfig MissionFrom(const ControllerConfig& c) {
  MissionConfig m = c.mission;
  m.node_names.clear();
  for (const drivers::NodeConfig& n : c.devices.nodes) m.node_names.push_back(n.name);
  return m;
}

}  // namespace

Controller::Controller(const ControllerConfig& config, drivers::CanTransport& transport, Clock& clock,
                       Observer& observer, anytime_mcts::PushPlanner& planner, LockstepPlant* plant,
                       VirtualClock* lockstep)
    : config_(config),
      clock_(clock),
      lockstep_(lockstep),
      kinematics_(config_.devices.arm.tool_length_m),
      profile_(config_.devices.bus.CyclePeriodNs(), config_.mission.budget.time_ms.value_or(0.0), config_.trace),
      transport_(transport, clock),
      observer_(observer, clock),
      planner_(planner, clock),
      hardware_(config_.devices, transport_),
      motion_(kinematics_, drivers::MotionLimitsFromConfig(config_.devices), 1.0 / config_.devices.bus.cycle_rate_hz),
      commands_(16),
      cycle_(hardware_, motion_, kinematics_, commands_, state_, config_.control, plant),
      mission_(MissionFrom(config_), clock, commands_, state_, observer_, planner_),
      thread_(clock, CycleFrom(config_)) {
  if (config_.estop_can_id) hardware_.WatchEStopId(*config_.estop_can_id);
  cycle_.SetProfile(&profile_, &transport_);
  mission_.SetProfile(&profile_);
  planner_.SetProfile(&profile_);
  cycle_.SetLockstepClock(lockstep_);
  mission_.SetLockstepClock(lockstep_);
  mission_.SetMotionModel(&kinematics_, drivers::MotionLimitsFromConfig(config_.devices),
                          1.0 / config_.devices.bus.cycle_rate_hz, config_.control.tool_box);
}

void Controller::SetRunSink(RunSink* sink) {
  transport_.SetSink(sink);
  observer_.SetSink(sink);
  planner_.SetSink(sink);
}

Controller::~Controller() {
  if (lockstep_ != nullptr) lockstep_->Hold(false);  // a held clock would keep the loop from stopping
  thread_.Stop();
}

ControllerReport Controller::Run() {
  ControllerReport report;
  // Lockstep: time starts when the mission has sent its first command.
  if (lockstep_ != nullptr) lockstep_->Hold(true);
  // Locked memory first (pages touched from here on stay resident), then the cycle's thread.
  const RealtimeReport memory = config_.realtime.lock_memory ? LockProcessMemory() : RealtimeReport{};
  report.realtime = thread_.Start(cycle_);
  report.realtime.memory_locked = memory.memory_locked;
  report.realtime.warnings.insert(report.realtime.warnings.begin(), memory.warnings.begin(), memory.warnings.end());
  if (log_) {
    for (const std::string& w : report.realtime.warnings) log_("warning: " + w);
  }
  report.start_ns = clock_.Now().time_since_epoch().count();
  report.mission = mission_.Run();
  report.end_ns = clock_.Now().time_since_epoch().count();
  thread_.RequestStop();
  if (lockstep_ != nullptr) lockstep_->Hold(false);
  thread_.Stop();
  report.cycle = thread_.stats();
  report.bus = hardware_.master().counters();
  report.transport = transport_.stats();
  report.encoder_samples_set_aside = hardware_.encoder_samples_set_aside();
  const LatencySummary compute = profile_.cycle_compute.Snapshot();
  report.cycle_compute_us_p50 = 1e-3 * static_cast<double>(compute.p50_ns);
  report.cycle_compute_us_p99 = 1e-3 * static_cast<double>(compute.p99_ns);
  report.cycle_compute_us_max = 1e-3 * static_cast<double>(compute.max_ns);
  return report;
}

}  // namespace foresight::rt
