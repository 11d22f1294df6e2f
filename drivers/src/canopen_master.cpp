#include "foresight/drivers/canopen_master.hpp"

#include <stdexcept>
#include <string>

namespace foresight::drivers {

CanopenMaster::CanopenMaster(const DeviceConfig& config, CanTransport& transport)
    : config_(config), transport_(transport) {
  const auto sdo_timeout_ns = static_cast<std::int64_t>(config.bus.sdo_timeout_ms) * 1'000'000;
  nodes_.reserve(config.nodes.size());
  // Route table: every id a configured node sends, resolved once here.
  for (std::size_t i = 0; i < config.nodes.size(); ++i) {
    const NodeConfig& n = config.nodes[i];
    nodes_.push_back(Node{SdoClient(n.node_id, sdo_timeout_ns),
                          {},
                          {},
                          {},
                          false,
                          0,
                          static_cast<std::int64_t>(n.heartbeat_timeout_ms) * 1'000'000,
                          false,
                          false});
    const auto node = static_cast<std::uint8_t>(i);
    for (std::size_t p = 0; p < n.tpdos.size(); ++p) {
      routes_[n.tpdos[p].cob_id] = RouteEntry{Route::kTpdo, node, static_cast<std::uint8_t>(p)};
    }
    routes_[kHeartbeatBase + n.node_id] = RouteEntry{Route::kHeartbeat, node, 0};
    routes_[kEmcyBase + n.node_id] = RouteEntry{Route::kEmcy, node, 0};
    routes_[kSdoTxBase + n.node_id] = RouteEntry{Route::kSdo, node, 0};
  }
}

void CanopenMaster::AddSdoStep(int node, const SdoStep& step) {
  nodes_[static_cast<std::size_t>(node)].script.push_back(step);
}

void CanopenMaster::StartScript(int node, std::int64_t now_ns) {
  NodeStatus& s = nodes_[static_cast<std::size_t>(node)].status;
  s.script = ScriptState::kRunning;
  s.script_step = -1;
  s.sdo_status = SdoStatus::kIdle;
  s.sdo_abort_code = 0;
  AdvanceScript(node, now_ns);
}

void CanopenMaster::Send(const CanFrame& frame) {
  const SendStatus st = transport_.Send(frame);
  if (st == SendStatus::kQueueFull || st == SendStatus::kBusOff || st == SendStatus::kError) ++counters_.send_failures;
}

void CanopenMaster::WatchEStopId(std::uint32_t id) {
  if (id == 0 || id > kMaxStandardId || routes_[id].route != Route::kNone || id == config_.bus.sync_cob_id) {
    throw std::invalid_argument("e-stop CAN id " + std::to_string(id) + ": not a free 11-bit id on this bus");
  }
  routes_[id] = RouteEntry{Route::kEStop, 0, 0};
}

void CanopenMaster::ProduceHeartbeat(std::int64_t now_ns) {
  if (config_.bus.master_heartbeat_ms <= 0 || now_ns < next_heartbeat_ns_) return;
  Send(EncodeHeartbeat(config_.bus.master_node_id, NmtState::kOperational));
  next_heartbeat_ns_ = now_ns + static_cast<std::int64_t>(config_.bus.master_heartbeat_ms) * 1'000'000;
}

void CanopenMaster::SendNmt(NmtCommand command, int node) {
  const std::uint8_t id = node < 0 ? 0 : config_.nodes[static_cast<std::size_t>(node)].node_id;
  Send(EncodeNmt(command, id));
}

void CanopenMaster::ArmHeartbeat(int node, std::int64_t now_ns) {
  Node& n = nodes_[static_cast<std::size_t>(node)];
  n.heartbeat_armed = true;
  n.heartbeat_since_ns = now_ns;
}

void CanopenMaster::DisarmHeartbeat(int node) { nodes_[static_cast<std::size_t>(node)].heartbeat_armed = false; }

void CanopenMaster::EnablePdos(int node, bool enabled) {
  Node& n = nodes_[static_cast<std::size_t>(node)];
  n.pdos_enabled = enabled;
  n.status.cycles_since_tpdo = 0;
}

void CanopenMaster::ClearFaults(int node) {
  NodeStatus& s = nodes_[static_cast<std::size_t>(node)].status;
  s.faults = 0;
  s.cycles_since_tpdo = 0;
}

void CanopenMaster::Dispatch(const CanFrame& frame, std::int64_t now_ns) {
  ++counters_.frames_received;
  if (frame.error) {
    ++counters_.error_frames;
    return;
  }
  const RouteEntry route = frame.extended || frame.remote ? RouteEntry{} : routes_[frame.id];
  if (route.route == Route::kNone) {
    ++counters_.unknown_id;
    return;
  }
  if (route.route == Route::kEStop) {
    estop_seen_ = true;
    return;
  }
  Node& n = nodes_[route.node];
  const NodeConfig& cfg = config_.nodes[route.node];
  switch (route.route) {
    case Route::kTpdo:
      if (!UnpackPdo(cfg.tpdos[route.pdo], frame, n.data)) {
        ++counters_.bad_length;
        return;
      }
      ++counters_.tpdo_received;
      ++n.status.tpdo_count;
      n.tpdo_this_cycle = true;
      return;
    case Route::kHeartbeat: {
      const auto hb = DecodeHeartbeat(frame);
      if (!hb) {
        ++counters_.bad_length;
        return;
      }
      ++counters_.heartbeats;
      // A boot-up from a node exchanging PDOs means it reset under us.
      if (hb->state == NmtState::kBootUp && n.pdos_enabled) n.status.faults |= node_fault::kUnexpectedBoot;
      n.status.nmt_state = hb->state;
      n.status.heartbeat_seen = true;
      n.status.last_heartbeat_ns = now_ns;
      n.heartbeat_since_ns = now_ns;
      return;
    }
    case Route::kEmcy: {
      const auto emcy = DecodeEmergency(frame);
      if (!emcy) {
        ++counters_.bad_length;
        return;
      }
      ++counters_.emergencies;
      ++n.status.emcy_count;
      n.status.last_emcy = *emcy;
      if (emcy->error_code != 0) n.status.faults |= node_fault::kEmergency;
      return;
    }
    case Route::kSdo:
      if (frame.dlc != 8) {
        ++counters_.bad_length;
        return;
      }
      n.sdo.OnFrame(frame);
      return;
    case Route::kNone:
    case Route::kEStop:
      return;  // handled before the node lookup
  }
}

void CanopenMaster::AdvanceScript(int node, std::int64_t now_ns) {
  Node& n = nodes_[static_cast<std::size_t>(node)];
  NodeStatus& s = n.status;
  if (s.script != ScriptState::kRunning) return;
  // The step in flight: wait, fail, or check what was read.
  if (s.script_step >= 0) {
    s.sdo_status = n.sdo.status();
    if (s.sdo_status == SdoStatus::kPending) return;
    if (s.sdo_status == SdoStatus::kTimeout && n.sdo_tries < kSdoTries) {
      // No answer: the same step again.
      const SdoStep& again = n.script[static_cast<std::size_t>(s.script_step)];
      ++n.sdo_tries;
      ++counters_.sdo_retries;
      Send(again.upload ? n.sdo.StartUpload(again.index, again.subindex, now_ns)
                        : n.sdo.StartDownload(again.index, again.subindex, again.value, again.size_bytes, now_ns));
      s.sdo_status = SdoStatus::kPending;
      return;
    }
    if (s.sdo_status != SdoStatus::kDone) {
      s.script = ScriptState::kFailed;
      s.sdo_abort_code = n.sdo.abort_code();
      s.faults |= node_fault::kSdoFailed;
      return;
    }
    const SdoStep& done = n.script[static_cast<std::size_t>(s.script_step)];
    if (done.upload) {
      s.sdo_value_read = n.sdo.value();
      if ((s.sdo_value_read & done.expect_mask) != (done.value & done.expect_mask)) {
        s.script = ScriptState::kFailed;
        s.sdo_abort_code = 0;
        s.faults |= node_fault::kSdoFailed;
        return;
      }
    }
  }
  // Next step, or done.
  ++s.script_step;
  if (s.script_step >= static_cast<int>(n.script.size())) {
    s.script = ScriptState::kDone;
    return;
  }
  const SdoStep& step = n.script[static_cast<std::size_t>(s.script_step)];
  n.sdo_tries = 1;
  Send(step.upload ? n.sdo.StartUpload(step.index, step.subindex, now_ns)
                   : n.sdo.StartDownload(step.index, step.subindex, step.value, step.size_bytes, now_ns));
  s.sdo_status = SdoStatus::kPending;
}

void CanopenMaster::ProcessInputs(std::int64_t now_ns) {
  for (Node& n : nodes_) n.tpdo_this_cycle = false;
  // Drain everything the transport holds (bounded by its ring).
  CanFrame frame;
  while (transport_.Receive(frame) == ReceiveStatus::kFrame) Dispatch(frame, now_ns);
  // Timeouts: heartbeat consumers, TPDO watchdogs, SDO transfers; then the scripts move on.
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    Node& n = nodes_[i];
    if (n.heartbeat_armed && now_ns - n.heartbeat_since_ns > n.heartbeat_timeout_ns) {
      n.status.faults |= node_fault::kHeartbeatLost;
    }
    if (n.pdos_enabled) {
      n.status.cycles_since_tpdo = n.tpdo_this_cycle ? 0 : n.status.cycles_since_tpdo + 1;
      if (!n.tpdo_this_cycle) ++counters_.tpdo_missed;
      if (n.status.cycles_since_tpdo > kPdoTimeoutCycles) n.status.faults |= node_fault::kPdoTimeout;
    }
    CanFrame abort;
    if (n.sdo.CheckTimeout(now_ns, abort)) Send(abort);
    AdvanceScript(static_cast<int>(i), now_ns);
  }
}

void CanopenMaster::SendOutputs() {
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (!nodes_[i].pdos_enabled) continue;
    for (const PdoMapping& pdo : config_.nodes[i].rpdos) {
      Send(PackPdo(pdo, nodes_[i].data));
      ++counters_.rpdo_sent;
    }
  }
  Send(EncodeSync(config_.bus.sync_cob_id));
  ++counters_.sync_sent;
  transport_.Flush();
}

}  // namespace foresight::drivers
