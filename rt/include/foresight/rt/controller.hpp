// The controller as one object: the robot's hardware interface over a CAN transport, the motion
// generator, the control cycle on its fixed-rate thread and the mission on the calling thread,
// joined by a command queue and a state buffer. On the robot: a SocketCAN transport, the wall
// clock, a camera observer. In simulation: a virtual bus, a virtual clock in lockstep with the
// plant on the other side of the bus. Nothing else differs.
#pragma once

#include "foresight/drivers/device_config.hpp"
#include "foresight/rt/control_cycle.hpp"
#include "foresight/rt/controller_profile.hpp"
#include "foresight/rt/cycle_thread.hpp"
#include "foresight/rt/mission.hpp"
#include "foresight/rt/run_tap.hpp"

#include <memory>
#include <optional>

namespace foresight::rt {

struct ControllerConfig {
  drivers::DeviceConfig devices;  // the bus, the drives (config/drives.yaml)
  RealtimeOptions realtime{};     // the cycle thread's; the period is the bus's cycle rate
  ControlConfig control{};
  MissionConfig mission{};
  std::optional<std::uint32_t> estop_can_id;  // a frame with this id latches the e-stop
  bool trace = false;                         // record trace events per thread (foresight run --profile)
};

// What a run measured besides the mission's result.
struct ControllerReport {
  MissionResult mission;
  CycleStats cycle;
  double cycle_compute_us_p50 = 0.0, cycle_compute_us_p99 = 0.0, cycle_compute_us_max = 0.0;  // Read..Write (profile)
  RealtimeReport realtime;
  std::int64_t start_ns = 0, end_ns = 0;        // the mission's run on the controller's clock
  drivers::MasterCounters bus;                  // the CANopen master's counters (after Run)
  drivers::TransportStats transport;            // the CAN transport's (after Run)
  std::uint64_t encoder_samples_set_aside = 0;  // position samples out of their axis's reach
};

class Controller {
 public:
  // Everything passed by reference must outlive the controller. `lockstep`: the virtual clock the
  // cycle holds and the mission releases (VirtualClock's protocol); null on the wall clock.
  Controller(const ControllerConfig& config, drivers::CanTransport& transport, Clock& clock, Observer& observer,
             anytime_mcts::PushPlanner& planner, LockstepPlant* plant = nullptr, VirtualClock* lockstep = nullptr);
  ~Controller();

  // Starts the cycle thread, runs the mission to its end, stops the thread.
  ControllerReport Run();
  // From any thread or a signal handler: latch an e-stop (the mission then ends with a fault).
  void RequestEStop() { cycle_.RequestEStop(); }
  // The mission's lines, and the real-time settings refused at start (one "warning: " line each).
  void SetLog(MissionLog log) {
    log_ = log;
    mission_.SetLog(std::move(log));
  }
  void SetDecisionHook(DecisionHook hook) { mission_.SetDecisionHook(std::move(hook)); }
  // After bring-up the arm holds, enabled, until `*go` reads true (Mission::SetOperatorGo).
  void SetOperatorGo(const std::atomic<bool>* go) { mission_.SetOperatorGo(go); }
  // The cycle thread's counters, from any thread (the service supervisor reads cycles).
  CycleStats cycle_stats() const { return thread_.stats(); }
  // What goes through the transport, the observer and the planner is told to `sink` (a run
  // recorder); set before Run, null to stop. The sink must outlive Run.
  void SetRunSink(RunSink* sink);

  const drivers::Ur5eKinematics& kinematics() const { return kinematics_; }
  const Clock& clock() const { return clock_; }
  // The latency histograms and trace rings (rt/controller_profile.hpp); written while Run runs.
  ControllerProfile& profile() { return profile_; }
  bool lockstep() const { return lockstep_ != nullptr; }

 private:
  ControllerConfig config_;
  MissionLog log_;
  Clock& clock_;
  VirtualClock* lockstep_;
  drivers::Ur5eKinematics kinematics_;
  ControllerProfile profile_;
  TappedTransport transport_;
  TappedObserver observer_;
  TappedPlanner planner_;
  drivers::RobotHardware hardware_;
  drivers::MotionGenerator motion_;
  SpscQueue<ControlCommand> commands_;
  TripleBuffer<RobotState> state_;
  ControlCycle cycle_;
  Mission mission_;
  CycleThread thread_;
};

}  // namespace foresight::rt
