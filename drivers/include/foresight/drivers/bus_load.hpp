// Bus budget: bits on the wire per control cycle from the PDO configuration, node count and
// bitrate. Pure functions; the figures behind `foresight bench can`.
#pragma once

#include "foresight/drivers/device_config.hpp"

namespace foresight::drivers {

// Bits of one classical data frame with `data_bytes` (0..8) bytes, including the 3-bit
// interframe space: 47 + 8n nominal for an 11-bit id (67 + 8n for 29-bit).
int FrameBitsNominal(int data_bytes, bool extended = false);
// The same plus the worst-case stuff bits, one per 4 bits of the stuffed region
// (34 + 8n bits for an 11-bit id, 54 + 8n for 29-bit): about 55 + 10n.
int FrameBitsWorstCase(int data_bytes, bool extended = false);

struct BusLoad {
  double cycle_rate_hz = 0.0;
  double frames_per_cycle = 0.0;  // SYNC + RPDOs + TPDOs + heartbeats (amortised)
  double bits_per_cycle_nominal = 0.0;
  double bits_per_cycle_worst = 0.0;
  double load_nominal = 0.0;           // fraction of the bus time
  double load_worst = 0.0;             // the budgeted figure
  double bus_time_per_cycle_us = 0.0;  // worst case
};

// Load of `config` at its own cycle rate, or at `cycle_rate_hz` when that is > 0.
BusLoad ComputeBusLoad(const DeviceConfig& config, double cycle_rate_hz = 0.0);

// The budget the default configuration must stay within (fraction of bus time).
inline constexpr double kBusLoadBudget = 0.6;

}  // namespace foresight::drivers
