// An in-process CAN bus in virtual time, with fault injection, for deterministic tests and the
// simulator. Frames are serialised on the bus one after another at the configured bitrate
// (worst-case bit stuffing) and delivered to every other port when virtual time reaches their
// end of transmission. Not thread-safe: one thread drives the bus and all its ports.
#pragma once

#include "foresight/drivers/can_transport.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace foresight::drivers {

struct VirtualBusOptions {
  double bitrate_bps = 1'000'000.0;
  std::size_t in_flight_capacity = 1024;  // frames on the wire at once, over all ports
  std::size_t controller_tx_slots = 10;   // per-port hardware TX queue (like a real controller)
  std::size_t backlog_capacity = 64;      // per-port back-pressure queue behind it
  std::size_t rx_capacity = 256;          // per-port receive ring (overflow is counted as dropped)
  std::uint64_t seed = 1;                 // fault-injection random stream
};

// Probabilities in [0, 1], applied to each frame independently with a seeded stream.
struct VirtualBusFaults {
  double drop_probability = 0.0;     // lost on the wire: no port receives it
  double corrupt_probability = 0.0;  // one data bit flipped (a faulty node that passes the CRC)
  double reorder_probability = 0.0;  // delivered after the frame sent next
  std::int64_t delay_ns = 0;         // extra latency added to every delivery
};

// Acceptance filter, SocketCAN semantics: accepted when (id & mask) == (filter_id & mask).
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
};

class VirtualCanBus;

// One node's connection to the bus; a CanTransport.
class VirtualCanPort final : public CanTransport {
 public:
  VirtualCanPort(const VirtualCanPort&) = delete;
  VirtualCanPort& operator=(const VirtualCanPort&) = delete;

  SendStatus Send(const CanFrame& frame) override;
  ReceiveStatus Receive(CanFrame& frame) override;
  void Flush() override;
  const TransportStats& stats() const override { return stats_; }

  // Only frames matching one of these filters are received (empty: all). Configure time.
  void SetFilters(const std::vector<CanFilter>& filters);
  // Fault: the controller's TX queue reports full (ENOBUFS) while set; frames back up.
  void SetTxBlocked(bool blocked) { tx_blocked_ = blocked; }
  std::size_t pending_tx() const { return backlog_.size(); }

 private:
  friend class VirtualCanBus;
  VirtualCanPort(VirtualCanBus& bus, int index, const VirtualBusOptions& options);
  bool Accepts(const CanFrame& frame) const;
  bool TrySubmit(const CanFrame& frame);

  VirtualCanBus& bus_;
  int index_;
  FrameQueue backlog_;
  FrameQueue rx_;
  std::vector<CanFilter> filters_;
  TransportStats stats_;
  std::size_t tx_in_controller_ = 0;
  bool tx_blocked_ = false;
};

class VirtualCanBus {
 public:
  explicit VirtualCanBus(const VirtualBusOptions& options = {});
  VirtualCanBus(const VirtualCanBus&) = delete;
  VirtualCanBus& operator=(const VirtualCanBus&) = delete;
  ~VirtualCanBus();

  // Adds a node (configure time: allocates). The port lives as long as the bus.
  VirtualCanPort& AddPort();

  // Advances virtual time and delivers every frame whose transmission ended by `now_ns`.
  // Time never goes backwards (an earlier time is ignored).
  void AdvanceTo(std::int64_t now_ns);
  std::int64_t now_ns() const { return now_ns_; }

  void SetFaults(const VirtualBusFaults& faults) { faults_ = faults; }
  // Fault: every port goes bus-off (error frame, sends refused) or recovers (restart frame).
  void SetBusOff(bool bus_off);
  bool bus_off() const { return bus_off_; }

  // Bits on the wire for one frame (worst-case stuffing), used for serialisation time.
  std::int64_t TransmissionTimeNs(const CanFrame& frame) const;
  std::uint64_t frames_on_wire() const { return frames_on_wire_; }

 private:
  friend class VirtualCanPort;
  struct InFlight {
    CanFrame frame;
    std::int64_t deliver_ns = 0;
    int sender = -1;
    bool lost = false;  // dropped on the wire: releases the sender's TX slot, reaches nobody
  };
  bool Submit(int sender, const CanFrame& frame);
  double NextUniform();
  void Deliver(const InFlight& item);

  VirtualBusOptions options_;
  VirtualBusFaults faults_;
  std::vector<std::unique_ptr<VirtualCanPort>> ports_;
  std::vector<InFlight> in_flight_;  // sorted by deliver_ns; capacity fixed at construction
  std::int64_t now_ns_ = 0;
  std::int64_t wire_free_ns_ = 0;
  std::uint64_t rng_state_;
  std::uint64_t frames_on_wire_ = 0;
  bool bus_off_ = false;
};

}  // namespace foresight::drivers
