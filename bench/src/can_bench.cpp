#include "foresight/bench/can_bench.hpp"

#include "foresight/bench/stats.hpp"
#include "foresight/drivers/bus_load.hpp"
#include "foresight/drivers/motion.hpp"
#include "foresight/drivers/robot_hardware.hpp"
#include "foresight/drivers/virtual_can_bus.hpp"
#include "foresight/models/data_files.hpp"
#include "foresight/sim_hil/drive_emulator.hpp"

#include <time.h>

#include <stdexcept>
#include <vector>

namespace foresight::bench {
namespace {

double NowUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

// One planner action's worth of motion: above, down, push, grasp, lift, release.
void EnqueueAction(drivers::MotionGenerator& motion, int k) {
  const double y = (k % 2 == 0) ? -0.08 : 0.08;
  motion.Enqueue(drivers::Primitive::MoveAbove(0.45, y, 0.15, 0.3 * (k % 3)));
  motion.Enqueue(drivers::Primitive::Descend(0.02));
  motion.Enqueue(drivers::Primitive::PushLine(0.5, y * 0.5));
  motion.Enqueue(drivers::Primitive::CloseGripper(60.0));
  motion.Enqueue(drivers::Primitive::Lift(0.2));
  motion.Enqueue(drivers::Primitive::OpenGripper(85.0));
}

}  // namespace

nlohmann::json RunCanBench(const CanBenchOptions& options) {
  const std::string path =
      options.config_path.empty() ? models::DataConfigFile("drives.yaml").string() : options.config_path;
  const drivers::DeviceConfig config = drivers::LoadDeviceConfig(path);
  drivers::VirtualCanBus bus({.bitrate_bps = config.bus.bitrate_bps});
  drivers::VirtualCanPort& master_port = bus.AddPort();
  drivers::VirtualCanPort& drive_port = bus.AddPort();
  drivers::RobotHardware hardware(config, master_port);
  sim_hil::DriveEmulatorOptions drive_options;
  drive_options.initial_joint_rad = {0.0, -1.6, 1.6, -1.57, -1.57, 0.0};
  drive_options.gripper_object_width_mm = 40.0;
  sim_hil::DriveEmulatorSet drives(config, drive_port, drive_options);
  const drivers::Ur5eKinematics kinematics(config.arm.tool_length_m);
  drivers::MotionGenerator motion(kinematics, drivers::MotionLimitsFromConfig(config), 1.0 / config.bus.cycle_rate_hz);
  const std::int64_t period_ns = config.bus.CyclePeriodNs();
  std::int64_t now_ns = 0;

  // The drives' side of a cycle (not timed): the bus and the emulators in 4 sub-steps.
  auto run_bus = [&] {
    for (int k = 1; k <= 4; ++k) {
      bus.AdvanceTo(now_ns + k * period_ns / 4);
      drives.Step(now_ns + k * period_ns / 4);
    }
    now_ns += period_ns;
  };
  // Bring-up.
  hardware.Configure(now_ns);
  for (int i = 0; i < 2000 && hardware.arm_state() != drivers::LifecycleState::kActive; ++i) {
    hardware.Read(now_ns);
    if (hardware.arm_state() == drivers::LifecycleState::kInactive) hardware.Activate();
    hardware.Write();
    run_bus();
  }
  if (hardware.arm_state() != drivers::LifecycleState::kActive) {
    throw std::runtime_error("bench can: the emulated drives did not come up: " +
                             hardware.DescribeFault(hardware.first_fault()));
  }
  motion.Reset(hardware.arm_commanded_rad());

  // Timed: the controller's CAN-side work per cycle.
  std::vector<double> cycle_us;
  cycle_us.reserve(static_cast<std::size_t>(options.cycles));
  int actions = 0;
  for (int i = 0; i < options.cycles; ++i) {
    if (motion.idle()) EnqueueAction(motion, actions++);
    const double t0 = NowUs();
    hardware.Read(now_ns);
    const drivers::MotionOutput out = motion.Step(hardware.gripper_status().moving);
    hardware.SetArmTargets(out.q_rad);
    if (out.gripper_command) hardware.CommandGripper(out.opening_mm, out.closing ? out.force_n : 100.0);
    hardware.Write();
    cycle_us.push_back(NowUs() - t0);
    run_bus();
  }
  if (hardware.first_fault().reason != drivers::FaultReason::kNone) {
    throw std::runtime_error("bench can: fault during the run: " + hardware.DescribeFault(hardware.first_fault()));
  }

  const drivers::BusLoad load = drivers::ComputeBusLoad(config);
  const drivers::BusLoad load_1khz = drivers::ComputeBusLoad(config, 1000.0);
  nlohmann::json report;
  report["config"] = path;
  report["drives"] = config.nodes.size();
  report["cycles"] = options.cycles;
  report["motion_actions"] = actions;
  report["us_per_cycle_p50"] = Median(cycle_us);
  report["us_per_cycle_p99"] = Percentile(cycle_us, 99.0);
  report["us_per_cycle_max"] = Percentile(cycle_us, 100.0);
  report["cycle_rate_hz"] = config.bus.cycle_rate_hz;
  report["bitrate_bps"] = config.bus.bitrate_bps;
  report["frames_per_cycle"] = load.frames_per_cycle;
  report["bits_per_cycle_worst"] = load.bits_per_cycle_worst;
  report["bus_time_per_cycle_us"] = load.bus_time_per_cycle_us;
  report["bus_load_default"] = load.load_worst;
  report["bus_load_default_nominal"] = load.load_nominal;
  report["bus_load_1khz"] = load_1khz.load_worst;
  report["bus_load_budget"] = drivers::kBusLoadBudget;
  report["bus_load_within_budget"] = load.load_worst <= drivers::kBusLoadBudget;
  report["frames_on_wire"] = bus.frames_on_wire();
  return report;
}

}  // namespace foresight::bench
