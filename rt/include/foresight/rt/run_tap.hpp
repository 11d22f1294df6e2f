// Where the controller's inputs and decisions can be watched: pass-through wrappers around the
// CAN transport, the observer and the planner that tell a RunSink what went through them. The
// controller always runs through them (rt::Controller owns one of each); with no sink they only
// forward. A recorder (rt/run_recorder.hpp) is a sink; a replay (rt/run_replay.hpp) feeds a run
// back through the same three doors. Everything the mission decides on passes one of them.
#pragma once

#include "foresight/anytime_mcts/planner.hpp"
#include "foresight/drivers/can_transport.hpp"
#include "foresight/rt/clock.hpp"
#include "foresight/rt/controller_profile.hpp"
#include "foresight/rt/observer.hpp"

#include <cstdint>

namespace foresight::rt {

// One call of the transport, in order: each Receive (a frame, nothing, or an error) and each
// Send. A Read drains the bus until nothing is left, so kNothing ends each drain.
struct CanLogEntry {
  enum class Kind : std::uint8_t { kReceived, kNothing, kReceiveError, kSent };
  Kind kind = Kind::kNothing;
  std::uint8_t send_status = 0;  // kSent: drivers::SendStatus
  std::int64_t t_ns = 0;         // the controller's clock at the call
  drivers::CanFrame frame{};     // kReceived, kSent
};

// One planner call as the planner answered it (before any late-plan or safety swap).
struct DecisionRecord {
  std::int64_t t_ns = 0;     // the request, on the controller's clock
  double decision_ms = 0.0;  // request to plan on the budget's clock (what rt::Decide measures)
  anytime_mcts::Plan plan;
};

class RunSink {
 public:
  virtual ~RunSink() = default;
  // On the cycle thread: wait-free and allocation-free.
  virtual void OnCan(const CanLogEntry& entry) = 0;
  // On the mission thread (may allocate and lock).
  // `asked_ns`: the not-before time asked for; `returned_ns`: the controller's clock when the
  // observer answered (in lockstep: the cycle that held the clock for the frame).
  virtual void OnObservation(std::int64_t asked_ns, std::int64_t returned_ns, const Observation& seen) = 0;
  virtual void OnDecision(const DecisionRecord& decision) = 0;
};

// Set the sink before the controller starts its threads; it must outlive them.
class TappedTransport final : public drivers::CanTransport {
 public:
  TappedTransport(drivers::CanTransport& inner, const Clock& clock) : inner_(inner), clock_(clock) {}
  void SetSink(RunSink* sink) { sink_ = sink; }

  drivers::SendStatus Send(const drivers::CanFrame& frame) override;
  drivers::ReceiveStatus Receive(drivers::CanFrame& frame) override;
  void Flush() override { inner_.Flush(); }
  const drivers::TransportStats& stats() const override { return inner_.stats(); }
  // The receive timestamp of the last frame received, and how many were (the cycle's thread).
  std::int64_t newest_received_ns() const { return newest_received_ns_; }
  std::uint64_t frames_received() const { return frames_received_; }

 private:
  drivers::CanTransport& inner_;
  const Clock& clock_;
  RunSink* sink_ = nullptr;
  std::int64_t newest_received_ns_ = 0;
  std::uint64_t frames_received_ = 0;
};

class TappedObserver final : public Observer {
 public:
  TappedObserver(Observer& inner, const Clock& clock) : inner_(inner), clock_(clock) {}
  void SetSink(RunSink* sink) { sink_ = sink; }
  Observation Observe(std::int64_t not_before_ns) override;

 private:
  Observer& inner_;
  const Clock& clock_;
  RunSink* sink_ = nullptr;
};

class TappedPlanner final : public anytime_mcts::PushPlanner {
 public:
  TappedPlanner(anytime_mcts::PushPlanner& inner, const Clock& clock) : inner_(inner), clock_(clock) {}
  void SetSink(RunSink* sink) { sink_ = sink; }
  // Each decision's latency, and with a trace each worker's search span (mission thread).
  void SetProfile(ControllerProfile* profile) { profile_ = profile; }

  anytime_mcts::Plan Plan(const models::PlanarWorld& world, const anytime_mcts::Budget& budget) override;
  void Stop() override { inner_.Stop(); }
  anytime_mcts::WorkerAffinity worker_affinity() const override { return inner_.worker_affinity(); }

 private:
  anytime_mcts::PushPlanner& inner_;
  const Clock& clock_;
  RunSink* sink_ = nullptr;
  ControllerProfile* profile_ = nullptr;
};

}  // namespace foresight::rt
