#include "foresight/rt/run_replay.hpp"

#include "foresight/rt/record_codec.hpp"
#include "foresight/rt/run_recorder.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

namespace foresight::rt {
namespace {

using nlohmann::json;

CanLogEntry::Kind ReceivedKind(const std::string& kind, std::size_t index) {
  if (kind == "frame") return CanLogEntry::Kind::kReceived;
  if (kind == "nothing") return CanLogEntry::Kind::kNothing;
  if (kind == "error") return CanLogEntry::Kind::kReceiveError;
  throw std::runtime_error(std::string(kTopicCanRx) + " message " + std::to_string(index) + ": kind '" + kind + "'");
}

// A 64-bit integer member of a message (a fraction or a number out of range is refused).
std::int64_t Int64At(const json& m, const char* key) {
  return IntegerFromJson(m.at(key), key, std::numeric_limits<std::int64_t>::min(),
                         std::numeric_limits<std::int64_t>::max());
}

// One message of the log into the run, by its topic.
void TakeMessage(const std::string& topic, const json& m, std::int64_t t_ns, RunLog* log) {
  if (topic == kTopicCanRx) {
    CanLogEntry e;
    e.kind = ReceivedKind(m.at("kind").get<std::string>(), log->received.size());
    e.t_ns = t_ns;
    if (e.kind == CanLogEntry::Kind::kReceived) e.frame = CanFrameFromJson(m.at("frame"));
    log->received.push_back(e);
  } else if (topic == kTopicCanTx) {
    CanLogEntry e;
    e.kind = CanLogEntry::Kind::kSent;
    e.send_status = static_cast<std::uint8_t>(IntegerFromJson(m.at("status"), "status", 0, 255));
    e.t_ns = t_ns;
    e.frame = CanFrameFromJson(m.at("frame"));
    log->sent.push_back(e);
  } else if (topic == kTopicObservations) {
    log->observations.push_back(
        {Int64At(m, "asked_ns"), Int64At(m, "returned_ns"), ObservationFromJson(m.at("observation"))});
  } else if (topic == kTopicDecisions) {
    log->decisions.push_back({Int64At(m, "t_ns"), m.at("decision_ms").get<double>(), PlanFromJson(m.at("plan"))});
  } else if (topic == kTopicSummary) {
    log->summary = m.dump();
  }
}

std::string FrameText(const drivers::CanFrame& f) { return CanFrameJson(f).dump(); }

json WithoutTimestamp(json frame) {
  frame.erase("t_ns");
  return frame;
}

}  // namespace

RunLog ReadRunLog(const std::filesystem::path& path) {
  const McapContents contents = ReadMcap(path);
  RunLog log;
  log.damage = contents.damage;
  std::map<std::uint16_t, std::string> topics;
  for (const McapChannel& c : contents.channels) topics[c.id] = c.topic;
  for (const McapMetadata& m : contents.metadata) {
    if (m.name == "foresight") log.run = m.metadata;
    if (m.name == "config") log.config = m.metadata;
  }
  for (std::size_t i = 0; i < contents.messages.size(); ++i) {
    const McapMessage& msg = contents.messages[i];
    const auto topic = topics.find(msg.channel_id);
    if (topic == topics.end()) continue;
    try {
      const json m = json::parse(msg.data.begin(), msg.data.end());
      TakeMessage(topic->second, m, static_cast<std::int64_t>(msg.log_time_ns), &log);
    } catch (const std::exception& e) {
      throw std::runtime_error(path.string() + ": " + topic->second + " message " + std::to_string(i) + ": " +
                               e.what());
    }
  }
  if (log.run.empty() || log.config.empty()) {
    throw std::runtime_error(path.string() +
                             ": no 'foresight' and 'config' metadata: not a run recorded by foresight run --record");
  }
  return log;
}

ReplayRig::ReplayRig(const RunLog& log, VirtualClock& clock, anytime_mcts::PushPlanner* replanner)
    : log_(log), clock_(clock), replanner_(replanner) {}

void ReplayRig::Diverge(std::int64_t t_ns, const char* channel, std::string expected, std::string actual) {
  if (diverged_.exchange(true)) return;
  divergence_ = Divergence{t_ns, channel, std::move(expected), std::move(actual)};
}

drivers::SendStatus ReplayRig::Send(const drivers::CanFrame& frame) {
  const std::int64_t now_ns = clock_.Now().time_since_epoch().count();
  if (next_sent_ >= log_.sent.size()) {
    // Past a damaged log's end nothing is known; past a whole log's end the controller did more.
    if (!log_.damage) Diverge(now_ns, kTopicCanTx, "nothing more (the log ends)", FrameText(frame));
    exhausted_.store(true, std::memory_order_release);
    return drivers::SendStatus::kSent;
  }
  const CanLogEntry& want = log_.sent[next_sent_++];
  if (!(want.frame == frame)) {
    Diverge(now_ns, kTopicCanTx,
            WithoutTimestamp(CanFrameJson(want.frame)).dump() + " at " + std::to_string(want.t_ns) + " ns",
            WithoutTimestamp(CanFrameJson(frame)).dump());
  }
  ++stats_.tx_frames;
  return static_cast<drivers::SendStatus>(want.send_status);
}

drivers::ReceiveStatus ReplayRig::Receive(drivers::CanFrame& frame) {
  if (next_received_ >= log_.received.size()) {
    exhausted_.store(true, std::memory_order_release);
    return drivers::ReceiveStatus::kEmpty;
  }
  const CanLogEntry& e = log_.received[next_received_++];
  if (e.kind == CanLogEntry::Kind::kNothing) return drivers::ReceiveStatus::kEmpty;
  if (e.kind == CanLogEntry::Kind::kReceiveError) return drivers::ReceiveStatus::kError;
  frame = e.frame;
  CountReceived(frame, stats_);
  return drivers::ReceiveStatus::kFrame;
}

void ReplayRig::AdvanceTo(std::int64_t) {
  // The recorded observer answered at the end of the cycle that started at `hold_at_ns`.
  const std::int64_t at = hold_at_ns_.load(std::memory_order_acquire);
  if (at >= 0 && clock_.Now().time_since_epoch().count() >= at) {
    hold_at_ns_.store(-1, std::memory_order_relaxed);
    answered_.store(true, std::memory_order_release);
    clock_.Hold(true);
  }
}

Observation ReplayRig::Observe(std::int64_t not_before_ns) {
  if (next_observation_ >= log_.observations.size()) {
    exhausted_.store(true, std::memory_order_release);
    throw std::runtime_error("replay: the log has no more observations (" + std::to_string(log_.observations.size()) +
                             " recorded)");
  }
  const RecordedObservation& r = log_.observations[next_observation_++];
  const std::int64_t now_ns = clock_.Now().time_since_epoch().count();
  if (r.asked_ns != not_before_ns) {
    Diverge(now_ns, kTopicObservations, "asked for a frame after " + std::to_string(r.asked_ns) + " ns",
            "asked for a frame after " + std::to_string(not_before_ns) + " ns");
  }
  // Let time run, as the recorded observer did, until the cycle it answered in.
  if (r.returned_ns > now_ns) {
    answered_.store(false, std::memory_order_relaxed);
    hold_at_ns_.store(r.returned_ns, std::memory_order_release);
    while (!answered_.load(std::memory_order_acquire)) {
      if (clock_.held() && !answered_.load(std::memory_order_acquire)) clock_.Hold(false);
      std::this_thread::yield();
    }
  }
  return r.seen;
}

anytime_mcts::Plan ReplayRig::Plan(const models::PlanarWorld& world, const anytime_mcts::Budget& budget) {
  const std::int64_t now_ns = clock_.Now().time_since_epoch().count();
  if (next_decision_ >= log_.decisions.size()) {
    exhausted_.store(true, std::memory_order_release);
    throw std::runtime_error("replay: the log has no more decisions (" + std::to_string(log_.decisions.size()) +
                             " recorded)");
  }
  const DecisionRecord& d = log_.decisions[next_decision_++];
  decision_clock_ns_ += std::llround(d.decision_ms * 1e6);
  // Against the clock the search cannot be repeated; with an iteration budget it is, exactly.
  if (replanner_ == nullptr || budget.time_ms) return d.plan;
  anytime_mcts::Budget again = budget;
  again.clock = nullptr;
  again.thread_iterations = d.plan.stats.per_thread_iterations;  // where each recorded thread stopped
  anytime_mcts::Plan plan = replanner_->Plan(world, again);
  ++plans_checked_;
  const std::string want = PlanJson(d.plan).dump(), got = PlanJson(plan).dump();
  if (want != got) Diverge(now_ns, kTopicDecisions, want, got);
  return plan;
}

std::chrono::steady_clock::time_point ReplayRig::Now() const {
  return std::chrono::steady_clock::time_point(std::chrono::nanoseconds(decision_clock_ns_));
}

std::string ReplayRig::Unused() const {
  std::string left;
  auto add = [&left](std::size_t used, std::size_t all, const char* what) {
    if (used < all) left += (left.empty() ? "" : ", ") + std::to_string(all - used) + " " + what;
  };
  add(next_sent_, log_.sent.size(), "sent frame(s)");
  add(next_received_, log_.received.size(), "received entries");
  add(next_observation_, log_.observations.size(), "observation(s)");
  add(next_decision_, log_.decisions.size(), "decision(s)");
  return left;
}

namespace {

// The recorded outcome against the replayed one.
std::optional<Divergence> CompareOutcome(const RunLog& log, const MissionResult& r, std::int64_t t_ns) {
  if (log.summary.empty()) return std::nullopt;
  const json s = json::parse(log.summary);
  const std::string want =
      s.value("reason", std::string()) + " after " + std::to_string(s.value("actions", -1)) + " action(s)";
  const std::string got = r.reason + " after " + std::to_string(r.actions) + " action(s)";
  if (want == got) return std::nullopt;
  return Divergence{t_ns, kTopicSummary, want, got};
}

std::int64_t StartNs(const RunLog& log) {
  const auto it = log.run.find("clock_start_ns");
  return it == log.run.end() || it->second.empty() ? 0 : std::stoll(it->second);
}

}  // namespace

ReplayResult Replay(const RunLog& log, ControllerConfig config, anytime_mcts::PushPlanner* replanner) {
  VirtualClock clock{TimePoint(Nanoseconds(StartNs(log)))};
  ReplayRig rig(log, clock, replanner);
  config.realtime.fifo_priority = 0;
  config.realtime.lock_memory = false;
  config.mission.budget.clock = &rig;
  ReplayResult result;
  result.damaged_log = log.damage.has_value();
  {
    Controller controller(config, rig, clock, rig, rig, &rig, &clock);
    try {
      const ControllerReport report = controller.Run();
      result.divergence = rig.divergence()
                              ? rig.divergence()
                              : CompareOutcome(log, report.mission, clock.Now().time_since_epoch().count());
    } catch (const std::runtime_error& e) {
      result.stopped = e.what();
    }
  }
  if (!result.divergence) result.divergence = rig.divergence();
  result.unused = rig.Unused();
  result.frames_checked = rig.frames_checked();
  result.plans_checked = rig.plans_checked();
  result.decisions_used = rig.decisions_used();
  return result;
}

}  // namespace foresight::rt
