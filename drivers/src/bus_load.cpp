#include "foresight/drivers/bus_load.hpp"

namespace foresight::drivers {

int FrameBitsNominal(int data_bytes, bool extended) { return (extended ? 67 : 47) + 8 * data_bytes; }

int FrameBitsWorstCase(int data_bytes, bool extended) {
  const int stuffed_region = (extended ? 54 : 34) + 8 * data_bytes;
  return FrameBitsNominal(data_bytes, extended) + (stuffed_region - 1) / 4;
}

BusLoad ComputeBusLoad(const DeviceConfig& config, double cycle_rate_hz) {
  BusLoad load;
  load.cycle_rate_hz = cycle_rate_hz > 0.0 ? cycle_rate_hz : config.bus.cycle_rate_hz;
  const double cycle_s = 1.0 / load.cycle_rate_hz;
  auto add = [&](double frames, int bytes) {
    load.frames_per_cycle += frames;
    load.bits_per_cycle_nominal += frames * FrameBitsNominal(bytes);
    load.bits_per_cycle_worst += frames * FrameBitsWorstCase(bytes);
  };
  // Every cycle: one SYNC, every RPDO and every TPDO.
  add(1.0, 0);
  for (const NodeConfig& node : config.nodes) {
    for (const PdoMapping& pdo : node.rpdos) add(1.0, pdo.ByteLength());
    for (const PdoMapping& pdo : node.tpdos) add(1.0, pdo.ByteLength());
    // Heartbeats: one 1-byte frame per producer period, spread over the cycles.
    add(cycle_s / (node.heartbeat_period_ms * 1e-3), 1);
  }
  const double bits_available = config.bus.bitrate_bps * cycle_s;
  load.load_nominal = load.bits_per_cycle_nominal / bits_available;
  load.load_worst = load.bits_per_cycle_worst / bits_available;
  load.bus_time_per_cycle_us = load.bits_per_cycle_worst / config.bus.bitrate_bps * 1e6;
  return load;
}

}  // namespace foresight::drivers
