#include "foresight/drivers/fault_transport.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <utility>

namespace foresight::drivers {
namespace {

constexpr std::size_t kErrorFrameCapacity = 8;
constexpr const char* kExpectedFormat = "(expected KIND@START_S[+DURATION_S][:PARAM])";
constexpr std::array<CanFaultKind, kCanFaultKindCount> kAllKinds = {CanFaultKind::kLoss,    CanFaultKind::kDelay,
                                                                    CanFaultKind::kReorder, CanFaultKind::kCorrupt,
                                                                    CanFaultKind::kBusOff,  CanFaultKind::kTxFull};

bool HasRate(CanFaultKind kind) {
  return kind == CanFaultKind::kLoss || kind == CanFaultKind::kReorder || kind == CanFaultKind::kCorrupt;
}

// Shortest text that reads back to the same double.
std::string FormatDouble(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

// A whole-string decimal number, finite; no leading sign other than '-', no spaces.
bool ParseNumber(std::string_view text, double& value) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto result = std::from_chars(text.data(), end, value);
  return result.ec == std::errc() && result.ptr == end && std::isfinite(value);
}

[[noreturn]] void Fail(const std::string& text, const std::string& what) {
  throw std::invalid_argument("fault \"" + text + "\": " + what + " " + kExpectedFormat);
}

std::string Quoted(std::string_view value) {
  // Appends rather than "\"" + string: GCC 12 warns (-Wrestrict) on that operator+ falsely.
  std::string quoted;
  quoted.reserve(value.size() + 2);
  quoted += '"';
  quoted += value;
  quoted += '"';
  return quoted;
}

// Seconds (>= 0, or > 0 for a duration) to nanoseconds.
std::int64_t ParseSeconds(const std::string& text, const char* field, std::string_view value, bool positive) {
  double seconds = 0.0;
  if (!ParseNumber(value, seconds)) Fail(text, std::string(field) + " " + Quoted(value) + " is not a number");
  if (positive ? seconds <= 0.0 : seconds < 0.0) {
    Fail(text, std::string(field) + " " + Quoted(value) + (positive ? " is not positive" : " is negative"));
  }
  if (seconds > 1e9) Fail(text, std::string(field) + " " + Quoted(value) + " is out of range (at most 1e9 s)");
  return std::llround(seconds * 1e9);
}

CanFaultKind ParseKind(const std::string& text, std::string_view name) {
  for (const CanFaultKind kind : kAllKinds) {
    if (name == CanFaultName(kind)) return kind;
  }
  std::string known;
  for (const CanFaultKind kind : kAllKinds) known += std::string(known.empty() ? "" : ", ") + CanFaultName(kind);
  Fail(text, "unknown kind " + Quoted(name) + ", known kinds are " + known);
}

double ParseRate(const std::string& text, std::string_view value) {
  double rate = 0.0;
  if (!ParseNumber(value, rate)) Fail(text, "rate " + Quoted(value) + " is not a number");
  if (rate < 0.0 || rate > 1.0) Fail(text, "rate " + Quoted(value) + " is not in [0, 1]");
  return rate;
}

struct DelayUnit {
  const char* suffix;
  std::int64_t ns;
};
constexpr std::array<DelayUnit, 4> kDelayUnits = {{{"s", 1'000'000'000}, {"ms", 1'000'000}, {"us", 1'000}, {"ns", 1}}};

std::int64_t ParseDelay(const std::string& text, std::string_view value) {
  // Two-letter units first, so "6ms" is not read as "6m" seconds.
  for (std::size_t i = kDelayUnits.size(); i-- > 0;) {
    const std::string_view suffix = kDelayUnits[i].suffix;
    if (value.size() <= suffix.size() || value.substr(value.size() - suffix.size()) != suffix) continue;
    double amount = 0.0;
    if (!ParseNumber(value.substr(0, value.size() - suffix.size()), amount)) {
      Fail(text, "delay " + Quoted(value) + " is not a number");
    }
    const double ns = amount * static_cast<double>(kDelayUnits[i].ns);
    if (!(ns >= 1.0)) Fail(text, "delay " + Quoted(value) + " is not positive (at least 1ns)");
    if (ns > 1e18) Fail(text, "delay " + Quoted(value) + " is out of range");
    return std::llround(ns);
  }
  Fail(text, "delay " + Quoted(value) + " has no unit (ns, us, ms or s)");
}

std::string FormatDelay(std::int64_t delay_ns) {
  for (const DelayUnit& unit : kDelayUnits) {
    if (delay_ns % unit.ns == 0) return std::to_string(delay_ns / unit.ns) + unit.suffix;
  }
  return std::to_string(delay_ns) + "ns";
}

}  // namespace

bool FaultWindow::Contains(std::int64_t now_ns) const {
  if (now_ns < start_ns) return false;
  if (duration_ns < 0) return true;
  // Unsigned difference: exact for any now >= start, no overflow.
  return static_cast<std::uint64_t>(now_ns) - static_cast<std::uint64_t>(start_ns) <
         static_cast<std::uint64_t>(duration_ns);
}

const char* CanFaultName(CanFaultKind kind) {
  switch (kind) {
    case CanFaultKind::kLoss:
      return "can_loss";
    case CanFaultKind::kDelay:
      return "can_delay";
    case CanFaultKind::kReorder:
      return "can_reorder";
    case CanFaultKind::kCorrupt:
      return "can_corrupt";
    case CanFaultKind::kBusOff:
      return "bus_off";
    case CanFaultKind::kTxFull:
      return "tx_full";
  }
  return "unknown";
}

CanFault ParseCanFault(const std::string& text, std::int64_t origin_ns) {
  const std::size_t at = text.find('@');
  if (at == std::string::npos) Fail(text, "no \"@\" after the kind");
  const std::string_view view = text;
  CanFault fault;
  fault.kind = ParseKind(text, view.substr(0, at));

  // Split START[+DURATION] from :PARAM; a '+' right after an exponent belongs to the number.
  const std::string_view rest = view.substr(at + 1);
  const std::size_t colon = rest.find(':');
  const std::string_view times = rest.substr(0, colon);
  std::size_t plus = std::string_view::npos;
  for (std::size_t i = 1; i < times.size(); ++i) {
    if (times[i] == '+' && times[i - 1] != 'e' && times[i - 1] != 'E') {
      plus = i;
      break;
    }
  }
  fault.window.start_ns = origin_ns + ParseSeconds(text, "start time", times.substr(0, plus), false);
  fault.window.duration_ns =
      plus == std::string_view::npos ? -1 : ParseSeconds(text, "duration", times.substr(plus + 1), true);

  // The parameter: required for rates and delays, refused elsewhere.
  const char* name = CanFaultName(fault.kind);
  if (HasRate(fault.kind)) {
    if (colon == std::string_view::npos) Fail(text, std::string(name) + " needs a rate after \":\"");
    fault.rate = ParseRate(text, rest.substr(colon + 1));
  } else if (fault.kind == CanFaultKind::kDelay) {
    if (colon == std::string_view::npos) Fail(text, std::string(name) + " needs a delay after \":\" (e.g. 6ms)");
    fault.delay_ns = ParseDelay(text, rest.substr(colon + 1));
  } else if (colon != std::string_view::npos) {
    Fail(text, std::string(name) + " takes no parameter, got " + Quoted(rest.substr(colon)));
  }
  return fault;
}

std::string FormatCanFault(const CanFault& fault, std::int64_t origin_ns) {
  std::string text = CanFaultName(fault.kind);
  text += '@' + FormatDouble(static_cast<double>(fault.window.start_ns - origin_ns) / 1e9);
  if (fault.window.duration_ns >= 0) text += '+' + FormatDouble(static_cast<double>(fault.window.duration_ns) / 1e9);
  if (HasRate(fault.kind)) text += ':' + FormatDouble(fault.rate);
  if (fault.kind == CanFaultKind::kDelay) text += ':' + FormatDelay(fault.delay_ns);
  return text;
}

FaultTransport::FaultTransport(CanTransport& inner, std::vector<CanFault> faults, std::uint64_t seed)
    : inner_(inner),
      faults_(std::move(faults)),
      rng_state_(seed),
      now_ns_(std::numeric_limits<std::int64_t>::min()),
      backlog_(kBacklogCapacity),
      error_rx_(kErrorFrameCapacity),
      delay_line_(kDelayCapacity) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const CanFault& f = faults_[i];
    const std::string where = "fault " + std::to_string(i) + " (" + CanFaultName(f.kind) + "): ";
    if (HasRate(f.kind) && !(f.rate >= 0.0 && f.rate <= 1.0)) {
      throw std::invalid_argument(where + "rate " + FormatDouble(f.rate) + " is not in [0, 1]");
    }
    if (f.kind == CanFaultKind::kDelay && f.delay_ns <= 0) {
      throw std::invalid_argument(where + "delay_ns " + std::to_string(f.delay_ns) + " is not positive");
    }
  }
  first_injected_ns_.fill(-1);
  merged_ = inner_.stats();
}

void FaultTransport::SetNow(std::int64_t now_ns) {
  if (now_ns < now_ns_) return;
  now_ns_ = now_ns;
  UpdateActive();
  if (active_[Index(CanFaultKind::kBusOff)] != bus_off_) RaiseBusState(!bus_off_);
  ReleaseDue();
}

void FaultTransport::UpdateActive() {
  active_.fill(false);
  rate_.fill(0.0);
  delay_ns_ = 0;
  for (const CanFault& f : faults_) {
    if (!f.window.Contains(now_ns_)) continue;
    const std::size_t k = Index(f.kind);
    active_[k] = true;
    rate_[k] = std::max(rate_[k], f.rate);
    if (f.kind == CanFaultKind::kDelay) delay_ns_ = std::max(delay_ns_, f.delay_ns);
  }
}

void FaultTransport::RaiseBusState(bool bus_off) {
  // The frame a kernel driver raises, counted now so stats() reports the state for the whole window.
  bus_off_ = bus_off;
  CanFrame frame =
      bus_off ? MakeBusStateErrorFrame(BusState::kBusOff, false) : MakeBusStateErrorFrame(BusState::kErrorActive, true);
  frame.timestamp_ns = now_ns_;
  ApplyErrorFrame(frame, own_);
  if (bus_off) MarkInjected(CanFaultKind::kBusOff);
  if (!error_rx_.Push(frame)) ++own_.rx_dropped;
}

void FaultTransport::MarkInjected(CanFaultKind kind) {
  std::int64_t& first = first_injected_ns_[Index(kind)];
  if (first < 0) first = now_ns_;
}

double FaultTransport::NextUniform() {
  // splitmix64, as the virtual bus: a deterministic stream, identical on every platform.
  rng_state_ += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = rng_state_;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

SendStatus FaultTransport::Send(const CanFrame& frame) {
  if (bus_off_) {
    ++counters_.refused_bus_off;
    ++own_.tx_rejected;
    return SendStatus::kBusOff;
  }
  // The tx_full backlog: taken while the fault is active, and afterwards until it has drained.
  const bool tx_full = active_[Index(CanFaultKind::kTxFull)];
  if (!tx_full) DrainBacklog();
  if (tx_full || !backlog_.empty()) {
    if (!backlog_.Push(frame)) {
      ++counters_.refused_tx_full;
      ++own_.tx_rejected;
      return SendStatus::kQueueFull;
    }
    ++own_.tx_queued;
    if (tx_full) MarkInjected(CanFaultKind::kTxFull);
    return SendStatus::kQueued;
  }
  ReleaseDue();
  return PassWire(frame);
}

SendStatus FaultTransport::PassWire(const CanFrame& frame) {
  CanFrame f = frame;
  SendStatus status = SendStatus::kSent;
  // Draws in a fixed order (loss, corrupt, bit, reorder), each only while its fault is active.
  const bool lost = active_[Index(CanFaultKind::kLoss)] && NextUniform() < rate_[Index(CanFaultKind::kLoss)];
  if (lost) {
    ++counters_.lost;
    MarkInjected(CanFaultKind::kLoss);
  } else {
    if (active_[Index(CanFaultKind::kCorrupt)] && f.dlc > 0 && !f.remote &&
        NextUniform() < rate_[Index(CanFaultKind::kCorrupt)]) {
      const auto bit = std::min(static_cast<unsigned>(NextUniform() * 8.0 * f.dlc), 8u * f.dlc - 1u);
      f.data[bit / 8] = static_cast<std::uint8_t>(f.data[bit / 8] ^ (1u << (bit % 8)));
      ++counters_.corrupted;
      MarkInjected(CanFaultKind::kCorrupt);
    }
    if (active_[Index(CanFaultKind::kReorder)] && !has_held_ && NextUniform() < rate_[Index(CanFaultKind::kReorder)]) {
      held_ = f;
      has_held_ = true;
      ++counters_.reordered;
      MarkInjected(CanFaultKind::kReorder);
      return SendStatus::kSent;
    }
    status = Emit(f);
  }
  // A held frame goes right after the frame that overtook it (even one lost on the wire).
  ReleaseHeld();
  return status;
}

SendStatus FaultTransport::Emit(const CanFrame& frame) {
  const bool delay = active_[Index(CanFaultKind::kDelay)];
  if (!delay && delay_size_ == 0) return inner_.Send(frame);
  // Into the delay line: delayed, or queued behind delayed frames so order is kept.
  if (delay_size_ == delay_line_.size()) {
    ++counters_.lost;
    ++counters_.delay_overflow;
    return SendStatus::kSent;
  }
  Delayed& slot = delay_line_[(delay_head_ + delay_size_) % delay_line_.size()];
  slot.frame = frame;
  slot.release_ns = delay ? now_ns_ + delay_ns_ : now_ns_;
  ++delay_size_;
  if (delay) {
    ++counters_.delayed;
    MarkInjected(CanFaultKind::kDelay);
  }
  return SendStatus::kSent;
}

void FaultTransport::ReleaseDue() {
  // The inner transport counts what it does with each frame; Send already said kSent.
  while (delay_size_ > 0 && delay_line_[delay_head_].release_ns <= now_ns_) {
    const CanFrame frame = delay_line_[delay_head_].frame;
    delay_head_ = (delay_head_ + 1) % delay_line_.size();
    --delay_size_;
    inner_.Send(frame);
  }
}

void FaultTransport::ReleaseHeld() {
  if (!has_held_) return;
  has_held_ = false;
  Emit(held_);
}

void FaultTransport::DrainBacklog() {
  while (!backlog_.empty() && !bus_off_ && !active_[Index(CanFaultKind::kTxFull)]) {
    const SendStatus status = PassWire(backlog_.Front());
    // Refused for now: the frame stays at the front and is retried on the next Flush.
    if (status == SendStatus::kQueueFull || status == SendStatus::kBusOff) return;
    CanFrame done;
    backlog_.Pop(done);
    // The inner transport is backing up: let its own queue drain first.
    if (status == SendStatus::kQueued) return;
  }
}

ReceiveStatus FaultTransport::Receive(CanFrame& frame) {
  if (error_rx_.Pop(frame)) return ReceiveStatus::kFrame;
  return inner_.Receive(frame);
}

void FaultTransport::Flush() {
  ReleaseDue();
  if (!active_[Index(CanFaultKind::kReorder)]) ReleaseHeld();
  DrainBacklog();
  ReleaseDue();
  inner_.Flush();
}

const TransportStats& FaultTransport::stats() const {
  merged_ = inner_.stats();
  merged_.tx_queued += own_.tx_queued;
  merged_.tx_rejected += own_.tx_rejected;
  merged_.rx_dropped += own_.rx_dropped;
  merged_.error_frames += own_.error_frames;
  merged_.bus_off_events += own_.bus_off_events;
  merged_.restarts += own_.restarts;
  if (own_.state == BusState::kBusOff) merged_.state = BusState::kBusOff;
  return merged_;
}

}  // namespace foresight::drivers
