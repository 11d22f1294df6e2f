// Test rig: the default device configuration on a virtual bus, the robot hardware on one port
// and the drive emulators on another, stepped in virtual time. Each control cycle: Read, (the
// test's commands), Write, then the bus and the drives run through the cycle in 4 sub-steps.
#pragma once

#include "foresight/drivers/device_config.hpp"
#include "foresight/drivers/robot_hardware.hpp"
#include "foresight/drivers/virtual_can_bus.hpp"
#include "foresight/sim_hil/drive_emulator.hpp"
#include "test_files.hpp"

namespace foresight::testing {

struct VirtualRig {
  explicit VirtualRig(const sim_hil::DriveEmulatorOptions& options = {}, std::uint64_t bus_seed = 1)
      : config(drivers::LoadDeviceConfig(foresight::testing::SourceConfigFile("drives.yaml"))),
        bus(drivers::VirtualBusOptions{.seed = bus_seed}),
        master_port(bus.AddPort()),
        drive_port(bus.AddPort()),
        hardware(config, master_port),
        drives(config, drive_port, options),
        period_ns(config.bus.CyclePeriodNs()) {}

  drivers::HardwareStatus Read() { return hardware.Read(now_ns); }
  void WriteAndRun() {
    hardware.Write();
    for (int k = 1; k <= 4; ++k) {
      const std::int64_t t = now_ns + k * period_ns / 4;
      bus.AdvanceTo(t);
      drives.Step(t);
    }
    now_ns += period_ns;
  }
  void Cycle() {
    Read();
    WriteAndRun();
  }
  void Run(int cycles) {
    for (int i = 0; i < cycles; ++i) Cycle();
  }
  // Configure and activate everything; false if it takes more than `max_cycles`.
  bool BringUp(int max_cycles = 500) {
    hardware.Configure(now_ns);
    int n = 0;
    for (; n < max_cycles && !AllIn(drivers::LifecycleState::kInactive); ++n) Cycle();
    hardware.Activate();
    for (; n < max_cycles && hardware.arm_state() != drivers::LifecycleState::kActive; ++n) Cycle();
    for (; n < max_cycles && hardware.gripper_state() != drivers::LifecycleState::kActive; ++n) Cycle();
    return n < max_cycles;
  }
  bool AllIn(drivers::LifecycleState state) const {
    for (int i = 0; i < static_cast<int>(config.nodes.size()); ++i) {
      if (hardware.node_state(i) != state) return false;
    }
    return true;
  }

  drivers::DeviceConfig config;
  drivers::VirtualCanBus bus;
  drivers::VirtualCanPort& master_port;
  drivers::VirtualCanPort& drive_port;
  drivers::RobotHardware hardware;
  sim_hil::DriveEmulatorSet drives;
  std::int64_t period_ns;
  std::int64_t now_ns = 0;
};

}  // namespace foresight::testing
