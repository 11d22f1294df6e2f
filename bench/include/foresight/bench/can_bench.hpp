// `foresight bench can`: the controller's per-cycle cost on the CAN side (PDO encode/decode,
// CANopen master, CiA 402 state machines, gripper logic, motion interpolation and IK) for the
// default 7 drives, against the drive emulators on a virtual bus; and the bus budget of the
// default configuration (drivers::ComputeBusLoad).
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace foresight::bench {

struct CanBenchOptions {
  std::string config_path;  // empty: the default device configuration
  int cycles = 20000;       // control cycles timed (after bring-up)
};

// Runs the benchmark; returns the JSON report (keys us_per_cycle_p50, us_per_cycle_p99,
// us_per_cycle_max, bus_load_default (fraction of bus time, worst-case stuffing),
// bus_load_default_nominal, bus_load_1khz, bus_time_per_cycle_us, frames_per_cycle, ...).
// Throws std::runtime_error when the emulated drives cannot be brought up.
nlohmann::json RunCanBench(const CanBenchOptions& options);

}  // namespace foresight::bench
