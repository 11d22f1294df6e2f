// `foresight replay FILE.mcap`: the controller run again on a recorded run (rt/run_recorder.hpp),
// in lockstep on a virtual clock. ReplayRig stands in for everything outside the controller: it
// is the CAN transport (it hands back each recorded Receive in order and checks each Send against
// the recorded one), the lockstep plant (it holds the clock at the cycles where the recorded
// observations were answered), the observer (it answers with the recorded observations), and the
// planner. A decision made with an iteration budget is planned again and checked against the log;
// one made against the clock cannot be made again and is taken from the log, with its recorded
// latency on the rig's decision clock (so a late plan is discarded again). The first difference
// is kept: when, on which channel, what the log says and what the controller did. Exact for runs
// recorded in lockstep; a wall-clock run replays in order up to its first difference.
#pragma once

#include "foresight/rt/clock.hpp"
#include "foresight/rt/control_cycle.hpp"
#include "foresight/rt/controller.hpp"
#include "foresight/rt/mcap.hpp"
#include "foresight/rt/run_tap.hpp"

#include <atomic>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace foresight::rt {

struct RecordedObservation {
  std::int64_t asked_ns = 0, returned_ns = 0;
  Observation seen;
};

// A recorded run as the replay needs it. Throws McapError when the file is not MCAP and
// std::runtime_error naming the channel and message index when a message is malformed.
struct RunLog {
  std::vector<CanLogEntry> received;  // each Receive, in order
  std::vector<CanLogEntry> sent;      // each Send, in order
  std::vector<RecordedObservation> observations;
  std::vector<DecisionRecord> decisions;
  McapMap run;                       // metadata "foresight": version, command line, options
  McapMap config;                    // metadata "config": configuration file name -> text
  std::string summary;               // the run's summary JSON; empty when the log ends before it
  std::optional<McapDamage> damage;  // where the file is damaged; what precedes it is above
};
RunLog ReadRunLog(const std::filesystem::path& path);

struct Divergence {
  std::int64_t t_ns = 0;  // the controller's clock
  std::string channel;    // kTopicCanTx, kTopicDecisions, kTopicObservations, kTopicCanRx
  std::string expected, actual;
};

class ReplayRig final : public drivers::CanTransport,
                        public LockstepPlant,
                        public Observer,
                        public anytime_mcts::PushPlanner,
                        public anytime_mcts::TimeSource {
 public:
  // `replanner`: plans the decisions recorded with an iteration budget again (null: every plan
  // comes from the log). Everything must outlive the rig.
  ReplayRig(const RunLog& log, VirtualClock& clock, anytime_mcts::PushPlanner* replanner);

  // CanTransport (the cycle thread).
  drivers::SendStatus Send(const drivers::CanFrame& frame) override;
  drivers::ReceiveStatus Receive(drivers::CanFrame& frame) override;
  void Flush() override {}
  const drivers::TransportStats& stats() const override { return stats_; }
  // LockstepPlant (the cycle thread).
  void AdvanceTo(std::int64_t now_ns) override;
  // Observer, PushPlanner (the mission thread).
  Observation Observe(std::int64_t not_before_ns) override;
  anytime_mcts::Plan Plan(const models::PlanarWorld& world, const anytime_mcts::Budget& budget) override;
  void Stop() override {}
  // The decision clock: moves only by each recorded decision's latency.
  std::chrono::steady_clock::time_point Now() const override;

  // After the run (threads stopped).
  const std::optional<Divergence>& divergence() const { return divergence_; }
  std::size_t frames_checked() const { return next_sent_; }
  std::size_t plans_checked() const { return plans_checked_; }
  std::size_t decisions_used() const { return next_decision_; }
  // Whether every recorded entry was used: a replay that stops early has not reproduced the run.
  std::string Unused() const;
  // True once the log has nothing more to hand back (the mission is then stopped).
  bool exhausted() const { return exhausted_.load(std::memory_order_acquire); }

 private:
  void Diverge(std::int64_t t_ns, const char* channel, std::string expected, std::string actual);

  const RunLog& log_;
  VirtualClock& clock_;
  anytime_mcts::PushPlanner* replanner_;
  drivers::TransportStats stats_{};
  std::size_t next_received_ = 0, next_sent_ = 0, next_observation_ = 0, next_decision_ = 0, plans_checked_ = 0;
  std::atomic<std::int64_t> hold_at_ns_{-1};  // the pending observation's answer time
  std::atomic<bool> answered_{false};
  std::atomic<bool> exhausted_{false};
  std::int64_t decision_clock_ns_ = 0;
  std::atomic<bool> diverged_{false};
  std::optional<Divergence> divergence_;
};

struct ReplayResult {
  std::optional<Divergence> divergence;  // the first difference, if any
  std::string stopped;                   // why the controller stopped early (the log ran out), if it did
  std::string unused;                    // recorded entries the controller never asked for
  std::size_t frames_checked = 0, plans_checked = 0, decisions_used = 0;
  bool damaged_log = false;  // then only what precedes the damage could be checked
  // Every frame and plan as recorded, and (for a whole log) the run used all of the log.
  bool identical() const { return !divergence && (damaged_log || (stopped.empty() && unused.empty())); }
};

// Runs a controller of `config` on the log, in lockstep from the recorded start time (the real-
// time settings are dropped: nothing here needs them), and compares: frames, plans, and the
// recorded outcome (reason and actions) with the replayed one.
ReplayResult Replay(const RunLog& log, ControllerConfig config, anytime_mcts::PushPlanner* replanner);

}  // namespace foresight::rt
