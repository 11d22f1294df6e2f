#include "foresight/drivers/virtual_can_bus.hpp"

#include "foresight/drivers/bus_load.hpp"

#include <algorithm>

namespace foresight::drivers {

VirtualCanPort::VirtualCanPort(VirtualCanBus& bus, int index, const VirtualBusOptions& options)
    : bus_(bus), index_(index), backlog_(options.backlog_capacity), rx_(options.rx_capacity) {}

void VirtualCanPort::SetFilters(const std::vector<CanFilter>& filters) { filters_ = filters; }

bool VirtualCanPort::Accepts(const CanFrame& frame) const {
  if (frame.error || filters_.empty()) return true;
  return std::any_of(filters_.begin(), filters_.end(),
                     [&](const CanFilter& f) { return (frame.id & f.mask) == (f.id & f.mask); });
}

bool VirtualCanPort::TrySubmit(const CanFrame& frame) {
  // The controller's own queue is the limit a real interface has (ENOBUFS when full).
  if (tx_blocked_ || tx_in_controller_ >= bus_.options_.controller_tx_slots) return false;
  if (!bus_.Submit(index_, frame)) return false;
  ++tx_in_controller_;
  ++stats_.tx_frames;
  return true;
}

SendStatus VirtualCanPort::Send(const CanFrame& frame) {
  if (bus_.bus_off_) {
    ++stats_.tx_rejected;
    return SendStatus::kBusOff;
  }
  // Keep order: a frame may go straight out only when nothing is waiting.
  Flush();
  if (backlog_.empty() && TrySubmit(frame)) return SendStatus::kSent;
  if (backlog_.Push(frame)) {
    ++stats_.tx_queued;
    return SendStatus::kQueued;
  }
  ++stats_.tx_rejected;
  return SendStatus::kQueueFull;
}

void VirtualCanPort::Flush() {
  while (!backlog_.empty() && !bus_.bus_off_ && TrySubmit(backlog_.Front())) {
    CanFrame sent;
    backlog_.Pop(sent);
  }
}

ReceiveStatus VirtualCanPort::Receive(CanFrame& frame) {
  if (!rx_.Pop(frame)) return ReceiveStatus::kEmpty;
  CountReceived(frame, stats_);
  return ReceiveStatus::kFrame;
}

VirtualCanBus::VirtualCanBus(const VirtualBusOptions& options) : options_(options), rng_state_(options.seed) {
  in_flight_.reserve(options.in_flight_capacity);
}

VirtualCanBus::~VirtualCanBus() = default;

VirtualCanPort& VirtualCanBus::AddPort() {
  ports_.push_back(
      std::unique_ptr<VirtualCanPort>(new VirtualCanPort(*this, static_cast<int>(ports_.size()), options_)));
  return *ports_.back();
}

std::int64_t VirtualCanBus::TransmissionTimeNs(const CanFrame& frame) const {
  const double bits = FrameBitsWorstCase(frame.dlc, frame.extended);
  return static_cast<std::int64_t>(bits * 1e9 / options_.bitrate_bps);
}

double VirtualCanBus::NextUniform() {
  // splitmix64: a deterministic stream, identical on every platform.
  rng_state_ += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = rng_state_;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

bool VirtualCanBus::Submit(int sender, const CanFrame& frame) {
  if (in_flight_.size() == in_flight_.capacity()) return false;
  // Serialise on the wire after whatever is already being transmitted.
  const std::int64_t start_ns = std::max(now_ns_, wire_free_ns_);
  wire_free_ns_ = start_ns + TransmissionTimeNs(frame);
  ++frames_on_wire_;
  InFlight item{frame, wire_free_ns_ + faults_.delay_ns, sender, false};
  // Faults, drawn in a fixed order so a seed reproduces a run exactly.
  const bool drop = NextUniform() < faults_.drop_probability;
  const bool corrupt = NextUniform() < faults_.corrupt_probability;
  const bool reorder = NextUniform() < faults_.reorder_probability;
  if (corrupt && item.frame.dlc > 0) {
    const auto bit = static_cast<unsigned>(NextUniform() * 8.0 * item.frame.dlc);
    item.frame.data[bit / 8] = static_cast<std::uint8_t>(item.frame.data[bit / 8] ^ (1u << (bit % 8)));
  }
  if (drop) {
    item.lost = true;
  } else if (reorder) {
    // Arrive just after the next frame on the wire would.
    item.deliver_ns += TransmissionTimeNs(frame) * 2 + 1;
  }
  const auto pos = std::upper_bound(in_flight_.begin(), in_flight_.end(), item.deliver_ns,
                                    [](std::int64_t t, const InFlight& f) { return t < f.deliver_ns; });
  in_flight_.insert(pos, item);
  return true;
}

void VirtualCanBus::Deliver(const InFlight& item) {
  if (item.sender >= 0) {
    VirtualCanPort& sender = *ports_[static_cast<std::size_t>(item.sender)];
    if (sender.tx_in_controller_ > 0) --sender.tx_in_controller_;
  }
  if (item.lost) return;
  for (auto& port : ports_) {
    if (port->index_ == item.sender || !port->Accepts(item.frame)) continue;
    CanFrame frame = item.frame;
    frame.timestamp_ns = item.deliver_ns;
    if (!port->rx_.Push(frame)) ++port->stats_.rx_dropped;
  }
}

void VirtualCanBus::AdvanceTo(std::int64_t now_ns) {
  if (now_ns < now_ns_) return;
  now_ns_ = now_ns;
  // Deliver in order of end of transmission; erase the delivered prefix at once.
  std::size_t delivered = 0;
  while (delivered < in_flight_.size() && in_flight_[delivered].deliver_ns <= now_ns_) {
    Deliver(in_flight_[delivered]);
    ++delivered;
  }
  in_flight_.erase(in_flight_.begin(), in_flight_.begin() + static_cast<std::ptrdiff_t>(delivered));
  for (auto& port : ports_) port->Flush();
}

void VirtualCanBus::SetBusOff(bool bus_off) {
  if (bus_off == bus_off_) return;
  bus_off_ = bus_off;
  // Frames still on the wire are lost; every controller reports the change.
  if (bus_off) {
    in_flight_.clear();
    wire_free_ns_ = now_ns_;
  }
  for (auto& port : ports_) {
    port->tx_in_controller_ = 0;
    CanFrame frame = bus_off ? MakeBusStateErrorFrame(BusState::kBusOff, false)
                             : MakeBusStateErrorFrame(BusState::kErrorActive, true);
    frame.timestamp_ns = now_ns_;
    if (!port->rx_.Push(frame)) ++port->stats_.rx_dropped;
  }
}

}  // namespace foresight::drivers
