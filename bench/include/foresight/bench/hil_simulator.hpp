// The simulated robot as its own process (foresight sim-hil): the reference world in arm mode and
// the drive emulators on a virtual CAN bus (bench/sim_robot.hpp), a bridge port between that bus
// and the external CAN link the controller is on, and a streaming RGB-D camera written into the
// shared-memory ring the controller's camera source reads. Two ways to keep time:
// - lockstep: each period is stepped when the controller asks for it through the clock segment
//   (rt/sim_link.hpp); frames are stamped on the controller's virtual clock; a controller silent
//   for controller_silence_ns is not waited for: the world runs on in real time, so the drives'
//   heartbeat consumers quick-stop the arm as they would on a robot whose controller died;
// - wall clock: periods paced on CLOCK_MONOTONIC (absolute sleeps), frames stamped on it; a
//   period that starts more than one period late is counted.
//
// StreamingCell is the same simulated robot and the controller in one process (the in-process
// twin the HIL tests compare with): the controller's bus port replaces the bridge, the robot's
// AdvanceTo the clock segment; everything else, camera ring included, is the same code.
#pragma once

#include "foresight/anytime_mcts/planner.hpp"
#include "foresight/bench/sim_robot.hpp"
#include "foresight/drivers/counted_transport.hpp"
#include "foresight/drivers/fault_transport.hpp"
#include "foresight/drivers/udp_can_transport.hpp"
#include "foresight/perception/shm_camera.hpp"
#include "foresight/rt/camera_observer.hpp"
#include "foresight/rt/controller.hpp"
#include "foresight/rt/sim_link.hpp"

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace foresight::bench {

class HilConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// config/sim.yaml.
struct HilConfig {
  std::filesystem::path devices_path;  // the drives.yaml both sides use
  double collision_margin_m = 0.001;
  double gripper_force_n = 40.0;
  Eigen::Vector3d home_B_m{0.45, 0.0, 0.30};  // the tool point at power-up (robot.yaml's mission.home_B_m)
  double camera_rate_hz = 30.0;
  double camera_latency_s = 0.020;
  bool depth_noise = true;
  std::string camera_segment = "/foresight-camera";
  int camera_slots = 4;
  bool lockstep = true;
  std::string clock_segment = "/foresight-sim-clock";
  std::int64_t controller_silence_ns = 500'000'000;
  std::uint16_t udp_local_port = 20000;  // the simulator's
  std::string udp_remote_address = "127.0.0.1";
  std::uint16_t udp_remote_port = 20001;  // the controller's
};

// Paths in the file are relative to its folder; errors name file:line:column and the key.
HilConfig LoadHilConfig(const std::filesystem::path& path);
HilConfig ParseHilConfig(std::string_view yaml_text, std::string_view source_name,
                         const std::filesystem::path& base_dir);

// "udp" (the configuration's ports) or "udp:LOCAL_PORT:HOST:REMOTE_PORT"; throws
// std::invalid_argument naming the text and the expected form.
drivers::UdpCanOptions ParseUdpLink(const std::string& text, std::uint16_t local_port,
                                    const std::string& remote_address, std::uint16_t remote_port);

// One side's CAN link, counted for lockstep: "udp", "udp:LOCAL_PORT:HOST:REMOTE_PORT" (defaults
// as given) or a SocketCAN interface (vcan0, can0). Throws std::invalid_argument for a bad text,
// std::runtime_error when the socket cannot be opened.
struct CanLink {
  std::unique_ptr<drivers::CanTransport> transport;
  std::unique_ptr<drivers::CountedTransport> counted;  // over `transport`
  std::string where;                                   // for messages
};
CanLink OpenCanLink(const std::string& text, std::uint16_t local_port, const std::string& remote_address,
                    std::uint16_t remote_port);

// A fault the simulator injects (sim-hil --fault KIND@START_S[+DURATION_S][:PARAM]); times on the
// controller's clock from its session's start. Kinds: can_loss:RATE, can_delay:DELAY (6ms),
// can_reorder:RATE, can_corrupt:RATE on the drives' frames to the controller; drive_emcy:NODE (a
// drive fault with EMCY), heartbeat_loss:NODE (its heartbeat muted for the duration),
// encoder_jump:NODE (the reported position jumps 0.2 rad); gripper_stall (the gripper stops
// where it is), gripper_slip (the pads lose their force); camera_dropout (no frames),
// camera_frozen (the last frame re-sent, same number), camera_latency:MS (frames that much later).
struct SimFault {
  std::string kind;
  drivers::FaultWindow window;  // start and duration (the whole session when none is given)
  int node = -1;                // drive faults: the device's index in drives.yaml
  double value = 0.0;           // camera_latency: ms
  std::optional<drivers::CanFault> can;
};
// Throws std::invalid_argument naming the text and what was expected.
SimFault ParseSimFault(const std::string& text);

// What an injected fault did: when it began and ended (controller clock, -1: not yet) and whether
// it acted on anything (a frame lost, a drive faulted, a frame withheld).
struct FaultEvent {
  std::string fault;
  std::int64_t began_ns = -1, ended_ns = -1;
  std::uint64_t acted = 0;
};

struct HilStats {
  std::uint64_t periods = 0;
  std::uint64_t sessions = 0;
  std::uint64_t late_periods = 0;    // wall clock: periods begun more than one period late
  std::uint64_t silent_periods = 0;  // lockstep: periods run on in real time, the controller silent
  std::uint64_t missing_frames = 0;  // controller frames announced that did not arrive in time
  double simulated_s = 0.0;
  double stepping_wall_s = 0.0;            // wall time spent stepping (waits for the controller excluded)
  double wall_s = 0.0;                     // from the first period to the end
  double silent_s = 0.0;                   // simulated time run on while the controller was silent
  double tool_moved_while_silent_m = 0.0;  // how far the tool point went after the controller fell silent
  double real_time_factor() const { return stepping_wall_s > 0.0 ? simulated_s / stepping_wall_s : 0.0; }
};

class HilSimulator {
 public:
  // The world and the link must outlive the simulator. Creates the camera ring (and, in
  // lockstep, the clock segment); throws std::runtime_error when either cannot be made.
  HilSimulator(sim_hil::ReferenceWorld& world, const HilConfig& config, const drivers::DeviceConfig& devices,
               drivers::CountedTransport& link, std::uint64_t trial);

  // Lockstep: serves controller sessions until one finishes (or, keep_running, until *stop).
  // Wall clock: steps in real time until *stop or max_s of simulated time.
  void Run(const std::atomic<bool>& stop, bool keep_running, double max_s);
  // Lockstep: end once the controller has been silent this long (simulated s; 0: never), e.g.
  // after it was killed, so the drives' reaction can be reported.
  void SetExitAfterSilence(double s) { exit_after_silence_s_ = s; }
  // Before Run. Throws std::invalid_argument for a drive index outside drives.yaml.
  void SetFaults(const std::vector<SimFault>& faults);
  const std::vector<FaultEvent>& fault_events() const { return events_; }
  // The tool point from the emulated joints (the arm's base frame) and each drive's CiA 402 state.
  Eigen::Vector3d tool_B_m();
  std::vector<std::string> drive_states();
  const HilStats& stats() const { return stats_; }
  SimRobot& robot() { return robot_; }
  // What the controller's last session saw: the target lifted and between both pads.
  bool target_held() const;
  // The target was held (lifted between the pads) and later fell back to the table.
  bool target_dropped() const { return dropped_; }

 private:
  void RunLockstep(const std::atomic<bool>& stop, bool keep_running);
  void RunWallClock(const std::atomic<bool>& stop, double max_s);
  void Acknowledge(std::uint32_t session);
  void Step(std::int64_t end_ns, std::uint64_t controller_frames, std::int64_t wait_ns);
  void ApplyFaults(std::int64_t controller_ns);
  void TrackTarget();

  sim_hil::ReferenceWorld& world_;
  HilConfig config_;
  drivers::CountedTransport& link_;
  std::int64_t period_ns_;
  drivers::VirtualCanBus bus_;
  drivers::VirtualCanPort& bridge_;
  perception::ShmCameraWriter camera_;
  SimRobot robot_;
  std::optional<rt::SimClockSegment> clock_;
  drivers::DeviceConfig devices_;
  double exit_after_silence_s_ = 0.0;
  Eigen::Vector3d silence_tool_B_m_ = Eigen::Vector3d::Zero();
  std::vector<SimFault> faults_;
  std::vector<FaultEvent> events_;
  std::unique_ptr<drivers::FaultTransport> wire_faults_;  // the drives' frames to the controller
  drivers::CanTransport* out_ = nullptr;                  // wire_faults_ or link_
  std::uint64_t camera_withheld_base_ = 0;
  bool held_once_ = false, dropped_ = false;
  HilStats stats_;
  std::uint32_t session_ = 0, done_ = 0;
  bool session_started_ = false;
  bool silent_ = false;  // the controller fell silent mid-session
  std::int64_t offset_ns_ = 0, last_end_ns_ = 0;
  std::int64_t fault_origin_ns_ = 0;  // fault windows count from here (simulated time)
  std::uint64_t rx_base_ = 0, tx_base_ = 0;
};

// The controller side's lockstep plant with its own CAN faults (bus_off, tx_full): each period
// tells the fault transport the controller's time, then steps `inner` (the simulator link).
class FaultTicker final : public rt::LockstepPlant {
 public:
  FaultTicker(drivers::FaultTransport& faults, rt::LockstepPlant& inner) : faults_(faults), inner_(inner) {}
  void AdvanceTo(std::int64_t now_ns) override {
    faults_.SetNow(now_ns);
    inner_.AdvanceTo(now_ns);
  }

 private:
  drivers::FaultTransport& faults_;
  rt::LockstepPlant& inner_;
};

// The streaming camera of a HIL configuration, as SimRobotOptions take it.
SimRobotOptions StreamingRobotOptions(const HilConfig& config, perception::ShmCameraWriter* ring, std::uint64_t trial);

// The in-process twin (see above). Real-time scheduling and memory locking are off, as in
// SimulatedCell. `segment` names this cell's camera ring (unique per process).
class StreamingCell {
 public:
  StreamingCell(sim_hil::ReferenceWorld& world, rt::ControllerConfig config, anytime_mcts::PushPlanner& planner,
                const HilConfig& hil, std::uint64_t trial, const rt::CameraObserverConfig& seeing,
                const std::string& segment);
  rt::Controller& controller() { return controller_; }
  SimRobot& robot() { return robot_; }
  rt::CameraObserver& camera() { return observer_; }

 private:
  rt::ControllerConfig config_;
  rt::VirtualClock clock_{rt::TimePoint(rt::Nanoseconds(0))};
  drivers::VirtualCanBus bus_;
  drivers::VirtualCanPort& master_;
  perception::ShmCameraWriter ring_;
  SimRobot robot_;
  perception::ShmCameraSource source_;
  rt::LockstepCamera lockstep_camera_;
  rt::CameraObserver observer_;
  rt::Controller controller_;
};

}  // namespace foresight::bench
