#include "foresight/bench/hil_simulator.hpp"

#include "foresight/drivers/socketcan_transport.hpp"
#include "foresight/drivers/yaml_reader.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>

namespace foresight::bench {
namespace {

using Reader = drivers::YamlReader<HilConfigError>;
using sim_hil::DriveEmulator;

std::int64_t SteadyNs() { return std::chrono::steady_clock::now().time_since_epoch().count(); }

bool Boolean(const Reader& r, const YAML::Node& n, const std::string& path) {
  const std::string t = n.IsScalar() ? n.Scalar() : std::string();
  if (t == "true") return true;
  if (t == "false") return false;
  r.Fail(n, path, "expected true or false, got '" + Reader::Text(n) + "'");
}

std::string Segment(const Reader& r, const YAML::Node& n, const std::string& path) {
  std::string t = n.IsScalar() ? n.Scalar() : std::string();
  if (t.size() < 2 || t[0] != '/' || t.find('/', 1) != std::string::npos || t.size() > 200) {
    r.Fail(n, path, "expected a shared-memory name like /foresight-camera, got '" + Reader::Text(n) + "'");
  }
  return t;
}

void ReadWorld(const Reader& r, const YAML::Node& n, HilConfig* c) {
  r.CheckKeys(n, "world", {"collision_margin_mm", "gripper_force_n", "home_B_m"});
  c->collision_margin_m =
      1e-3 * r.Number(r.Required(n, "world", "collision_margin_mm"), "world.collision_margin_mm", 0.0, 5.0);
  c->gripper_force_n = r.Number(r.Required(n, "world", "gripper_force_n"), "world.gripper_force_n", 1.0, 235.0);
  const YAML::Node home = r.Required(n, "world", "home_B_m");
  if (!home.IsSequence() || home.size() != 3) r.Fail(home, "world.home_B_m", "expected [x, y, z] in metres");
  for (int i = 0; i < 3; ++i) c->home_B_m[i] = r.Number(home[static_cast<std::size_t>(i)], "world.home_B_m", -1.0, 1.0);
}

void ReadCamera(const Reader& r, const YAML::Node& n, HilConfig* c) {
  r.CheckKeys(n, "camera", {"rate_hz", "latency_ms", "depth_noise", "segment", "slots"});
  c->camera_rate_hz = r.Number(r.Required(n, "camera", "rate_hz"), "camera.rate_hz", 1.0, 120.0);
  c->camera_latency_s = 1e-3 * r.Number(r.Required(n, "camera", "latency_ms"), "camera.latency_ms", 0.0, 1000.0);
  if (c->camera_latency_s * c->camera_rate_hz >= 1.0) {
    r.Fail(n["latency_ms"], "camera.latency_ms", "must be below the frame period (1000 / rate_hz ms)");
  }
  c->depth_noise = Boolean(r, r.Required(n, "camera", "depth_noise"), "camera.depth_noise");
  c->camera_segment = Segment(r, r.Required(n, "camera", "segment"), "camera.segment");
  c->camera_slots = static_cast<int>(r.Integer(r.Required(n, "camera", "slots"), "camera.slots", 2, 64));
}

void ReadTime(const Reader& r, const YAML::Node& n, HilConfig* c) {
  r.CheckKeys(n, "time", {"mode", "clock_segment", "controller_silence_ms"});
  const YAML::Node mode = r.Required(n, "time", "mode");
  const std::string m = mode.IsScalar() ? mode.Scalar() : std::string();
  if (m != "lockstep" && m != "wall_clock")
    r.Fail(mode, "time.mode", "expected lockstep or wall_clock, got '" + Reader::Text(mode) + "'");
  c->lockstep = m == "lockstep";
  c->clock_segment = Segment(r, r.Required(n, "time", "clock_segment"), "time.clock_segment");
  c->controller_silence_ns = static_cast<std::int64_t>(
      1e6 * r.Number(r.Required(n, "time", "controller_silence_ms"), "time.controller_silence_ms", 50.0, 60000.0));
}

void ReadCan(const Reader& r, const YAML::Node& n, HilConfig* c) {
  r.CheckKeys(n, "can", {"udp_local_port", "udp_remote", "udp_remote_port"});
  c->udp_local_port =
      static_cast<std::uint16_t>(r.Integer(r.Required(n, "can", "udp_local_port"), "can.udp_local_port", 1, 65535));
  const YAML::Node host = r.Required(n, "can", "udp_remote");
  if (!host.IsScalar() || host.Scalar().empty()) r.Fail(host, "can.udp_remote", "expected an IPv4 address");
  c->udp_remote_address = host.Scalar();
  c->udp_remote_port =
      static_cast<std::uint16_t>(r.Integer(r.Required(n, "can", "udp_remote_port"), "can.udp_remote_port", 1, 65535));
}

std::uint16_t Port(const std::string& text, const std::string& whole) {
  std::size_t used = 0;
  int value = -1;
  try {
    value = std::stoi(text, &used);
  } catch (const std::exception&) {
  }
  if (used != text.size() || value < 1 || value > 65535) {
    throw std::invalid_argument("CAN link \"" + whole + "\": port \"" + text +
                                "\" is not in 1..65535 (expected udp or udp:LOCAL_PORT:HOST:REMOTE_PORT)");
  }
  return static_cast<std::uint16_t>(value);
}

}  // namespace

HilConfig ParseHilConfig(std::string_view yaml_text, std::string_view source_name,
                         const std::filesystem::path& base_dir) {
  const Reader r(source_name);
  const YAML::Node root = r.Load(yaml_text);
  const std::string top = "(top level)";
  r.CheckKeys(root, top, {"devices", "world", "camera", "time", "can"});
  HilConfig c;
  const YAML::Node devices = r.Required(root, top, "devices");
  if (!devices.IsScalar() || devices.Scalar().empty()) r.Fail(devices, "devices", "expected a file name");
  c.devices_path = base_dir / devices.Scalar();
  std::error_code ec;  // a name the file system cannot hold is "no such file", not an exception
  if (!std::filesystem::is_regular_file(c.devices_path, ec))
    r.Fail(devices, "devices", "no such file: " + c.devices_path.string());
  ReadWorld(r, r.Required(root, top, "world"), &c);
  ReadCamera(r, r.Required(root, top, "camera"), &c);
  ReadTime(r, r.Required(root, top, "time"), &c);
  ReadCan(r, r.Required(root, top, "can"), &c);
  return c;
}

HilConfig LoadHilConfig(const std::filesystem::path& path) {
  return ParseHilConfig(Reader::ReadFile(path, "simulator configuration"), path.string(), path.parent_path());
}

drivers::UdpCanOptions ParseUdpLink(const std::string& text, std::uint16_t local_port,
                                    const std::string& remote_address, std::uint16_t remote_port) {
  drivers::UdpCanOptions o;
  o.local_port = local_port;
  o.remote_address = remote_address;
  o.remote_port = remote_port;
  if (text == "udp") return o;
  const std::string form = " (expected udp or udp:LOCAL_PORT:HOST:REMOTE_PORT)";
  if (text.rfind("udp:", 0) != 0) throw std::invalid_argument("CAN link \"" + text + "\": unknown kind" + form);
  const std::string rest = text.substr(4);
  const std::size_t a = rest.find(':'), b = rest.rfind(':');
  if (a == std::string::npos || a == b)
    throw std::invalid_argument("CAN link \"" + text + "\": expected three fields after udp:" + form);
  o.local_port = Port(rest.substr(0, a), text);
  o.remote_address = rest.substr(a + 1, b - a - 1);
  o.remote_port = Port(rest.substr(b + 1), text);
  if (o.remote_address.empty()) throw std::invalid_argument("CAN link \"" + text + "\": no host" + form);
  return o;
}

CanLink OpenCanLink(const std::string& text, std::uint16_t local_port, const std::string& remote_address,
                    std::uint16_t remote_port) {
  CanLink link;
  int fd = -1;
  if (text == "udp" || text.rfind("udp:", 0) == 0) {
    const drivers::UdpCanOptions o = ParseUdpLink(text, local_port, remote_address, remote_port);
    auto udp = std::make_unique<drivers::UdpCanTransport>(o);
    fd = udp->fd();
    link.where = "CAN over UDP :" + std::to_string(o.local_port) + " -> " + o.remote_address + ":" +
                 std::to_string(o.remote_port);
    link.transport = std::move(udp);
  } else {
    if (text.empty() || text.size() > 15 || text.find(':') != std::string::npos) {
      throw std::invalid_argument(
          "CAN link \"" + text +
          "\": not an interface name (expected udp, udp:LOCAL_PORT:HOST:REMOTE_PORT or an interface such as vcan0)");
    }
    drivers::SocketCanOptions o;
    o.interface = text;
    auto can = std::make_unique<drivers::SocketCanTransport>(o);
    fd = can->fd();
    link.where = "SocketCAN " + text;
    link.transport = std::move(can);
  }
  link.counted = std::make_unique<drivers::CountedTransport>(*link.transport, fd);
  return link;
}

SimFault ParseSimFault(const std::string& text) {
  const std::string form =
      " (expected KIND@START_S[+DURATION_S][:PARAM], KIND one of can_loss, can_delay, can_reorder, "
      "can_corrupt, drive_emcy, heartbeat_loss, encoder_jump, gripper_stall, gripper_slip, camera_dropout, "
      "camera_frozen, "
      "camera_latency)";
  SimFault f;
  const std::size_t at = text.find('@');
  f.kind = text.substr(0, at);
  if (at == std::string::npos) throw std::invalid_argument("fault \"" + text + "\": no @START_S" + form);
  if (f.kind.rfind("can_", 0) == 0) {
    f.can = drivers::ParseCanFault(text, 0);
    f.window = f.can->window;
    if (f.can->kind == drivers::CanFaultKind::kBusOff || f.can->kind == drivers::CanFaultKind::kTxFull) {
      throw std::invalid_argument("fault \"" + text +
                                  "\": bus-off and a full TX queue are the controller's (foresight run --fault)");
    }
    return f;
  }
  // The time window through the CAN parser's syntax (a stand-in kind), then the parameter.
  std::string rest = text.substr(at);
  std::string param;
  if (const std::size_t colon = rest.find(':'); colon != std::string::npos) {
    param = rest.substr(colon + 1);
    rest = rest.substr(0, colon);
  }
  try {
    f.window = drivers::ParseCanFault("bus_off" + rest, 0).window;
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("fault \"" + text + "\": bad time window" + form);
  }
  auto number = [&](const char* what) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(param, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (param.empty() || used != param.size() || !std::isfinite(v) || v < 0.0) {
      throw std::invalid_argument("fault \"" + text + "\": " + what + " \"" + param + "\" is not a number" + form);
    }
    return v;
  };
  if (f.kind == "drive_emcy" || f.kind == "heartbeat_loss" || f.kind == "encoder_jump") {
    f.node = static_cast<int>(number("drive index"));
  } else if (f.kind == "camera_latency") {
    f.value = number("latency in ms");
  } else if (f.kind != "camera_dropout" && f.kind != "camera_frozen" && f.kind != "gripper_stall" &&
             f.kind != "gripper_slip") {
    throw std::invalid_argument("fault \"" + text + "\": unknown kind \"" + f.kind + "\"" + form);
  } else if (!param.empty()) {
    throw std::invalid_argument("fault \"" + text + "\": " + f.kind + " takes no parameter" + form);
  }
  return f;
}

SimRobotOptions StreamingRobotOptions(const HilConfig& config, perception::ShmCameraWriter* ring, std::uint64_t trial) {
  SimRobotOptions o;
  o.home_B_m = config.home_B_m;
  o.gripper_force_n = config.gripper_force_n;
  o.camera.noise.enabled = config.depth_noise;
  o.camera.noise.seed = trial;
  o.stream = ring;
  o.stream_rate_hz = config.camera_rate_hz;
  o.stream_latency_s = config.camera_latency_s;
  return o;
}

namespace {

SimRobotOptions WithStart(SimRobotOptions o, std::int64_t start_ns) {
  o.start_ns = start_ns;
  return o;
}

}  // namespace

HilSimulator::HilSimulator(sim_hil::ReferenceWorld& world, const HilConfig& config,
                           const drivers::DeviceConfig& devices, drivers::CountedTransport& link, std::uint64_t trial)
    : world_(world),
      config_(config),
      link_(link),
      period_ns_(devices.bus.CyclePeriodNs()),
      bus_(drivers::VirtualBusOptions{.seed = trial + 1}),
      bridge_(bus_.AddPort()),
      camera_(config.camera_segment, sim_hil::CameraConfig{}.model, /*with_rgb=*/true, config.camera_slots),
      robot_(world, bus_, devices,
             WithStart(StreamingRobotOptions(config, &camera_, trial), config.lockstep ? 0 : SteadyNs()), nullptr),
      devices_(devices),
      out_(&link) {
  // The clock segment last: a controller that opens it finds the camera ring there already.
  if (config.lockstep) clock_.emplace(rt::SimClockSegment::Create(config.clock_segment, period_ns_));
}

Eigen::Vector3d HilSimulator::tool_B_m() {
  drivers::JointVector q;
  for (int j = 0; j < drivers::kArmJoints; ++j) q[j] = robot_.drives().drive(devices_.AxisNode(j)).position();
  return drivers::Ur5eKinematics(devices_.arm.tool_length_m).Forward(q).translation();
}

std::vector<std::string> HilSimulator::drive_states() {
  std::vector<std::string> states;
  states.reserve(static_cast<std::size_t>(robot_.drives().size()));
  for (int i = 0; i < robot_.drives().size(); ++i)
    states.emplace_back(drivers::Cia402StateName(robot_.drives().drive(i).state()));
  return states;
}

void HilSimulator::SetFaults(const std::vector<SimFault>& faults) {
  std::vector<drivers::CanFault> wire;
  for (const SimFault& f : faults) {
    if (f.node >= robot_.drives().size()) {
      throw std::invalid_argument("fault " + f.kind + ": drive index " + std::to_string(f.node) +
                                  " is not in drives.yaml (0.." + std::to_string(robot_.drives().size() - 1) + ")");
    }
    if (f.can) wire.push_back(*f.can);
    events_.push_back(FaultEvent{f.kind});
  }
  faults_ = faults;
  if (!wire.empty()) {
    wire_faults_ = std::make_unique<drivers::FaultTransport>(link_, wire, 0x5EEDu);
    out_ = wire_faults_.get();
  }
}

void HilSimulator::ApplyFaults(std::int64_t controller_ns) {
  if (wire_faults_) wire_faults_->SetNow(controller_ns);
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const SimFault& f = faults_[i];
    FaultEvent& e = events_[i];
    const bool active = f.window.Contains(controller_ns);
    const bool begins = active && e.began_ns < 0, ends = !active && e.began_ns >= 0 && e.ended_ns < 0;
    if (begins) e.began_ns = controller_ns;
    if (ends) e.ended_ns = controller_ns;
    if (!begins && !ends) continue;
    // Each fault acts where its window begins and, where it lasts, undoes itself where it ends.
    DriveEmulator* drive = f.node >= 0 ? &robot_.drives().drive(f.node) : nullptr;
    if (f.kind == "drive_emcy" && begins) {
      drive->InjectFault(0x2310);  // CiA 402: continuous over-current
      ++e.acted;
    } else if (f.kind == "heartbeat_loss") {
      drive->SetHeartbeatMuted(begins);
      e.acted += begins ? 1 : 0;
    } else if (f.kind == "encoder_jump" && begins) {
      drive->JumpEncoder(0.2);
      ++e.acted;
    } else if (f.kind == "gripper_stall") {
      robot_.drives().drive(devices_.GripperNode()).SetStalled(begins);
      e.acted += begins ? 1 : 0;
    } else if (f.kind == "gripper_slip") {
      robot_.SetGripScale(begins ? 0.0 : 1.0);
      e.acted += begins ? 1 : 0;
    }
  }
  TrackTarget();
  // The camera's faults, all of them at once: what is active now.
  SimRobot::CameraFault camera;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const SimFault& f = faults_[i];
    if (!f.window.Contains(controller_ns)) continue;
    camera.dropout = camera.dropout || f.kind == "camera_dropout";
    camera.frozen = camera.frozen || f.kind == "camera_frozen";
    if (f.kind == "camera_latency") camera.extra_latency_ns = static_cast<std::int64_t>(f.value * 1e6);
  }
  const std::uint64_t withheld = robot_.frames_withheld();
  robot_.SetCameraFault(camera);
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (faults_[i].kind.rfind("camera_", 0) == 0 && faults_[i].window.Contains(controller_ns)) {
      events_[i].acted = faults_[i].kind == "camera_latency"
                             ? std::max<std::uint64_t>(events_[i].acted, 1)
                             : std::max<std::uint64_t>(events_[i].acted, withheld - camera_withheld_base_);
    }
  }
  if (wire_faults_) {
    const drivers::FaultCounters& c = wire_faults_->counters();
    for (std::size_t i = 0; i < faults_.size(); ++i) {
      if (!faults_[i].can) continue;
      const std::string& k = faults_[i].kind;
      events_[i].acted = k == "can_loss"      ? c.lost
                         : k == "can_delay"   ? c.delayed
                         : k == "can_reorder" ? c.reordered
                                              : c.corrupted;
    }
  }
}

void HilSimulator::TrackTarget() {
  // Held: lifted 1 cm and between both pads; dropped: held once, then on the table again.
  const sim_hil::ArmGripperState& arm = robot_.arm();
  const bool held = arm.target_left && arm.target_right && world_.Pose(world_.target_index()).p_W.z() > 0.01 + 0.0225;
  if (held && !held_once_) held_once_ = true;
  const bool down = world_.Pose(world_.target_index()).p_W.z() < 0.03;
  if (held_once_ && down && !dropped_) dropped_ = true;
}

bool HilSimulator::target_held() const {
  const sim_hil::ArmGripperState& arm = robot_.arm();
  return arm.target_left && arm.target_right && world_.Pose(world_.target_index()).p_W.z() > 0.05;
}

void HilSimulator::Run(const std::atomic<bool>& stop, bool keep_running, double max_s) {
  if (config_.lockstep) {
    RunLockstep(stop, keep_running);
  } else {
    RunWallClock(stop, max_s);
  }
}

void HilSimulator::Acknowledge(std::uint32_t session) {
  rt::SimClockWords& w = clock_->words();
  session_ = session;
  session_started_ = false;
  done_ = 0;
  link_.Pump();
  rx_base_ = link_.frames_arrived();
  tx_base_ = link_.frames_sent();
  ++stats_.sessions;
  w.sim_frames.store(0, std::memory_order_relaxed);
  w.done.store(0, std::memory_order_relaxed);
  w.acked_session.store(session, std::memory_order_release);
  rt::FutexWake(w.done);
}

void HilSimulator::Step(std::int64_t end_ns, std::uint64_t controller_frames, std::int64_t wait_ns) {
  // Every frame the controller sent for this period, then onto the virtual bus at the period's
  // start, as the controller's own port would have put them there.
  const std::uint64_t total = rx_base_ + controller_frames;
  if (!link_.AwaitArrived(total, drivers::MonotonicNowNs() + wait_ns)) {
    stats_.missing_frames += total - link_.frames_arrived();
    rx_base_ = link_.frames_arrived() - controller_frames;
  }
  drivers::CanFrame f;
  while (link_.Receive(f) == drivers::ReceiveStatus::kFrame) {
    if (!f.error) bridge_.Send(f);
  }
  bridge_.Flush();
  ApplyFaults(end_ns - fault_origin_ns_);
  robot_.AdvanceTo(end_ns);
  // What the drives answered, back over the link (through the wire's faults, if any).
  while (bridge_.Receive(f) == drivers::ReceiveStatus::kFrame) {
    if (!f.error) out_->Send(f);
  }
  out_->Flush();
  ++stats_.periods;
}

void HilSimulator::RunLockstep(const std::atomic<bool>& stop, bool keep_running) {
  rt::SimClockWords& w = clock_->words();
  std::int64_t first_ns = -1;
  while (!stop.load(std::memory_order_relaxed)) {
    const std::uint32_t request = w.request.load(std::memory_order_acquire);
    const std::uint32_t session = w.session.load(std::memory_order_acquire);
    if (session != session_) {
      Acknowledge(session);
      continue;
    }
    if (session_ != 0 && w.controller_finished.load(std::memory_order_acquire) == session_ && request == done_) {
      if (!keep_running) break;
    }
    if (session_ == 0 || request == done_) {
      // Once silent, one period of real time per wait: the world runs on at the wall clock's pace.
      const std::int64_t timeout = silent_ ? period_ns_ : config_.controller_silence_ns;
      const std::int64_t before = SteadyNs();
      const std::uint32_t alive = w.controller_alive.load(std::memory_order_relaxed);
      rt::FutexWait(w.request, request, timeout);
      // Quiet: no request, and (until the silence is established) no keep-alive either: a
      // controller deciding on a held clock still bumps it, a killed one does not.
      const bool quiet = w.request.load(std::memory_order_acquire) == request && w.session.load() == session_ &&
                         SteadyNs() - before >= timeout &&
                         (silent_ || w.controller_alive.load(std::memory_order_relaxed) == alive);
      if (quiet && session_started_ && w.controller_finished.load() != session_) {
        // A controller gone quiet mid-session (killed, hung): the drives see its silence as they would.
        if (!silent_) silence_tool_B_m_ = tool_B_m();
        silent_ = true;
        last_end_ns_ += period_ns_;
        Step(last_end_ns_ + offset_ns_, 0, 0);
        ++stats_.silent_periods;
        stats_.silent_s += 1e-9 * static_cast<double>(period_ns_);
        stats_.tool_moved_while_silent_m = (tool_B_m() - silence_tool_B_m_).norm();
        if (exit_after_silence_s_ > 0.0 && stats_.silent_s >= exit_after_silence_s_) break;
      }
      continue;
    }
    silent_ = false;
    const std::int64_t end_ns = w.request_end_ns.load(std::memory_order_relaxed);
    const std::uint64_t frames = w.controller_frames.load(std::memory_order_relaxed);
    if (!session_started_) {
      // The world's time goes on across sessions; frames are stamped on the controller's clock.
      session_started_ = true;
      offset_ns_ = std::max<std::int64_t>(0, robot_.physics_now_ns() - (end_ns - period_ns_));
      robot_.SetStampOffset(offset_ns_);
      fault_origin_ns_ = offset_ns_;
    }
    const std::int64_t t0 = SteadyNs();
    if (first_ns < 0) first_ns = t0;
    const std::int64_t simulated = end_ns - last_end_ns_;
    Step(end_ns + offset_ns_, frames, 1'000'000'000);
    last_end_ns_ = end_ns;
    const std::int64_t t1 = SteadyNs();
    stats_.stepping_wall_s += 1e-9 * static_cast<double>(t1 - t0);
    stats_.simulated_s += 1e-9 * static_cast<double>(std::max<std::int64_t>(simulated, 0));
    stats_.wall_s = 1e-9 * static_cast<double>(t1 - first_ns);
    done_ = request;
    w.sim_frames.store(link_.frames_sent() - tx_base_, std::memory_order_relaxed);
    w.done.store(done_, std::memory_order_release);
    rt::FutexWake(w.done);
  }
}

void HilSimulator::RunWallClock(const std::atomic<bool>& stop, double max_s) {
  // Absolute deadlines on CLOCK_MONOTONIC; a late period is stepped at once and counted.
  const std::int64_t start = SteadyNs();
  fault_origin_ns_ = start;
  for (std::int64_t k = 1; !stop.load(std::memory_order_relaxed); ++k) {
    const std::int64_t deadline = start + k * period_ns_;
    if (max_s > 0.0 && 1e-9 * static_cast<double>(deadline - start) > max_s) break;
    timespec t{static_cast<time_t>(deadline / 1'000'000'000), static_cast<long>(deadline % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
    }
    const std::int64_t t0 = SteadyNs();
    if (t0 > deadline + period_ns_) ++stats_.late_periods;
    Step(deadline, 0, 0);
    const std::int64_t t1 = SteadyNs();
    stats_.stepping_wall_s += 1e-9 * static_cast<double>(t1 - t0);
    stats_.simulated_s += 1e-9 * static_cast<double>(period_ns_);
    stats_.wall_s = 1e-9 * static_cast<double>(t1 - start);
  }
}

StreamingCell::StreamingCell(sim_hil::ReferenceWorld& world, rt::ControllerConfig config,
                             anytime_mcts::PushPlanner& planner, const HilConfig& hil, std::uint64_t trial,
                             const rt::CameraObserverConfig& seeing, const std::string& segment)
    : config_([&] {
        config.realtime.fifo_priority = 0;
        config.realtime.lock_memory = false;
        return config;
      }()),
      bus_(drivers::VirtualBusOptions{.seed = trial + 1}),
      master_(bus_.AddPort()),
      ring_(segment, sim_hil::CameraConfig{}.model, /*with_rgb=*/true, hil.camera_slots),
      robot_(world, bus_, config_.devices, StreamingRobotOptions(hil, &ring_, trial), nullptr),
      source_(segment),
      lockstep_camera_(source_, robot_, clock_),
      observer_(lockstep_camera_,
                [&] {
                  rt::CameraObserverConfig c = seeing;
                  c.clock = &clock_;  // frames and the watchdog on the virtual clock
                  return c;
                }()),
      controller_(config_, master_, clock_, observer_, planner, &lockstep_camera_, &clock_) {}

}  // namespace foresight::bench
