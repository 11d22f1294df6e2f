// foresight_can_probe: the processes of the real-kernel test, each a peer on a SocketCAN
// interface (run inside the emulated kernel by run_kernel_tests.sh; usable on any CAN host).
//   send IFACE ID HEXDATA                send one frame through our backend
//   recv IFACE ID HEXDATA TIMEOUT_MS     wait for that frame; exit 0 when it arrives intact
//   ignore IFACE CONFIG WAIT_MS          a CANopen master listening; prints what it ignored
//   drives IFACE CONFIG DURATION_MS      the drive emulators of CONFIG, stepped every 1 ms
//   master IFACE CONFIG DURATION_MS      configure, activate, move every joint, grasp; exit 0 on success
// With FORESIGHT_READY_FILE set, that file is created once the socket is open, so a script can
// start the peer only when this process is listening.
#include "foresight/drivers/canopen_master.hpp"
#include "foresight/drivers/motion.hpp"
#include "foresight/drivers/robot_hardware.hpp"
#include "foresight/drivers/socketcan_transport.hpp"
#include "foresight/sim_hil/drive_emulator.hpp"

#include <poll.h>
#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>

namespace foresight::drivers {
namespace {

std::int64_t NowNs() { return MonotonicNowNs(); }

void SleepUntil(std::int64_t t_ns) {
  timespec ts{static_cast<time_t>(t_ns / 1'000'000'000), static_cast<long>(t_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

CanFrame ParseFrame(const std::string& id_hex, const std::string& data_hex) {
  CanFrame f;
  f.id = static_cast<std::uint32_t>(std::stoul(id_hex, nullptr, 16));
  f.extended = f.id > kMaxStandardId;
  f.dlc = static_cast<std::uint8_t>(data_hex.size() / 2);
  for (std::size_t i = 0; i < f.dlc && i < 8; ++i) {
    f.data[i] = static_cast<std::uint8_t>(std::stoul(data_hex.substr(2 * i, 2), nullptr, 16));
  }
  return f;
}

std::string Format(const CanFrame& f) {
  char text[40];
  int n = std::snprintf(text, sizeof text, "%03X#", f.id);
  for (std::size_t i = 0; i < f.dlc; ++i)
    n += std::snprintf(text + n, sizeof text - static_cast<std::size_t>(n), "%02X", f.data[i]);
  return text;
}

SocketCanTransport Open(const std::string& interface) {
  SocketCanOptions o;
  o.interface = interface;
  return SocketCanTransport(o);
}

// Tells a waiting script that the socket is open.
void SignalReady() {
  if (const char* path = std::getenv("FORESIGHT_READY_FILE")) std::ofstream(path) << "ready\n";
}

int Send(const std::string& interface, const std::string& id, const std::string& data) {
  SocketCanTransport t = Open(interface);
  SignalReady();
  const SendStatus s = t.Send(ParseFrame(id, data));
  std::printf("send: %s %s\n", Format(ParseFrame(id, data)).c_str(), s == SendStatus::kSent ? "sent" : "NOT sent");
  return s == SendStatus::kSent ? 0 : 1;
}

int Receive(const std::string& interface, const std::string& id, const std::string& data, int timeout_ms) {
  SocketCanTransport t = Open(interface);
  SignalReady();
  const CanFrame expected = ParseFrame(id, data);
  const std::int64_t deadline = NowNs() + static_cast<std::int64_t>(timeout_ms) * 1'000'000;
  while (NowNs() < deadline) {
    pollfd p{t.fd(), POLLIN, 0};
    ::poll(&p, 1, 10);
    CanFrame f;
    while (t.Receive(f) == ReceiveStatus::kFrame) {
      if (f.error || f.id != expected.id) continue;
      std::printf("recv: %s\n", Format(f).c_str());
      return f == expected ? 0 : 1;
    }
  }
  std::printf("recv: nothing with id %s within %d ms\n", id.c_str(), timeout_ms);
  return 1;
}

int Ignore(const std::string& interface, const std::string& config_path, int wait_ms) {
  const DeviceConfig config = LoadDeviceConfig(config_path);
  SocketCanTransport t = Open(interface);
  SignalReady();
  CanopenMaster master(config, t);
  const std::int64_t end = NowNs() + static_cast<std::int64_t>(wait_ms) * 1'000'000;
  while (NowNs() < end) {
    pollfd p{t.fd(), POLLIN, 0};
    ::poll(&p, 1, 10);
    master.ProcessInputs(NowNs());
  }
  const MasterCounters& c = master.counters();
  std::printf("ignore: frames=%llu unknown_id=%llu bad_length=%llu\n",
              static_cast<unsigned long long>(c.frames_received), static_cast<unsigned long long>(c.unknown_id),
              static_cast<unsigned long long>(c.bad_length));
  return 0;
}

int Drives(const std::string& interface, const std::string& config_path, int duration_ms) {
  const DeviceConfig config = LoadDeviceConfig(config_path);
  SocketCanTransport t = Open(interface);
  SignalReady();
  foresight::sim_hil::DriveEmulatorOptions options;
  options.initial_joint_rad = {0.1, -1.8, 1.7, -1.4, -1.57, 0.2};
  options.gripper_object_width_mm = 40.0;
  foresight::sim_hil::DriveEmulatorSet drives(config, t, options);
  const std::int64_t start = NowNs();
  std::int64_t next = start;
  while (next < start + static_cast<std::int64_t>(duration_ms) * 1'000'000) {
    drives.Step(NowNs());
    next += 1'000'000;
    SleepUntil(next);
  }
  std::printf("drives: %d emulated drives sent %llu frames, transport dropped %llu\n", drives.size(),
              static_cast<unsigned long long>(drives.frames_sent()),
              static_cast<unsigned long long>(t.stats().rx_dropped));
  return 0;
}

int Master(const std::string& interface, const std::string& config_path, int duration_ms) {
  const DeviceConfig config = LoadDeviceConfig(config_path);
  SocketCanTransport t = Open(interface);
  SignalReady();
  RobotHardware hardware(config, t);
  Ur5eKinematics kinematics(config.arm.tool_length_m);
  MotionGenerator motion(kinematics, MotionLimitsFromConfig(config), 1.0 / config.bus.cycle_rate_hz);
  JointVector goal;
  goal << 0.6, -1.4, 1.4, -1.7, -1.3, -0.3;
  const std::int64_t period = config.bus.CyclePeriodNs();
  const std::int64_t start = NowNs();
  std::int64_t next = start;
  int active_after = -1;
  bool moving = false;
  bool grasp_sent = false;
  hardware.Configure(start);
  for (int cycle = 0; next < start + static_cast<std::int64_t>(duration_ms) * 1'000'000; ++cycle) {
    const std::int64_t now = NowNs();
    hardware.Read(now);
    // Bring-up, then one joint move, then a grasp.
    bool all_inactive = true;
    for (int i = 0; i < static_cast<int>(config.nodes.size()); ++i) {
      all_inactive = all_inactive && hardware.node_state(i) == LifecycleState::kInactive;
    }
    if (all_inactive) hardware.Activate();
    if (hardware.arm_state() == LifecycleState::kActive && hardware.gripper_state() == LifecycleState::kActive) {
      if (active_after < 0) {
        active_after = cycle;
        motion.Reset(hardware.arm_commanded_rad());
        motion.Enqueue(Primitive::MoveJoints(goal));
        motion.Enqueue(Primitive::CloseGripper(80.0));
        moving = true;
      }
      const MotionOutput out = motion.Step(hardware.gripper_status().moving);
      hardware.SetArmTargets(out.q_rad);
      if (out.gripper_command) grasp_sent = hardware.CommandGripper(out.opening_mm, out.force_n);
    }
    hardware.Write();
    // Fixed rate: sleep to the next absolute deadline, skip (not catch up) missed ones.
    next += period;
    while (next < NowNs()) next += period;
    SleepUntil(next);
  }
  const double error = (hardware.arm_positions_rad() - goal).cwiseAbs().maxCoeff();
  const MasterCounters& c = hardware.master().counters();
  std::printf("master: active after %d cycles; joint error %.6f rad; grasp %s at %.1f mm\n", active_after, error,
              hardware.gripper_status().grasp_detected ? "detected" : "NOT detected",
              hardware.gripper_status().object_width_mm);
  std::printf("master: tpdo=%llu heartbeats=%llu unknown_id=%llu bad_length=%llu send_failures=%llu rx_dropped=%llu\n",
              static_cast<unsigned long long>(c.tpdo_received), static_cast<unsigned long long>(c.heartbeats),
              static_cast<unsigned long long>(c.unknown_id), static_cast<unsigned long long>(c.bad_length),
              static_cast<unsigned long long>(c.send_failures), static_cast<unsigned long long>(t.stats().rx_dropped));
  std::printf("master: arm %s, gripper %s; fault: %s\n", LifecycleStateName(hardware.arm_state()),
              LifecycleStateName(hardware.gripper_state()), hardware.DescribeFault(hardware.first_fault()).c_str());
  const bool ok = moving && grasp_sent && motion.idle() && error < 1e-3 && hardware.gripper_status().grasp_detected &&
                  hardware.first_fault().reason == FaultReason::kNone;
  return ok ? 0 : 1;
}

}  // namespace
}  // namespace foresight::drivers

int main(int argc, char** argv) {
  const std::string usage =
      "usage: foresight_can_probe send IFACE ID HEX | recv IFACE ID HEX TIMEOUT_MS | ignore IFACE CONFIG WAIT_MS |\n"
      "       drives IFACE CONFIG DURATION_MS | master IFACE CONFIG DURATION_MS\n";
  try {
    const std::string command = argc > 1 ? argv[1] : "";
    if (command == "send" && argc == 5) return foresight::drivers::Send(argv[2], argv[3], argv[4]);
    if (command == "recv" && argc == 6)
      return foresight::drivers::Receive(argv[2], argv[3], argv[4], std::atoi(argv[5]));
    if (command == "ignore" && argc == 5) return foresight::drivers::Ignore(argv[2], argv[3], std::atoi(argv[4]));
    if (command == "drives" && argc == 5) return foresight::drivers::Drives(argv[2], argv[3], std::atoi(argv[4]));
    if (command == "master" && argc == 5) return foresight::drivers::Master(argv[2], argv[3], std::atoi(argv[4]));
    std::fputs(usage.c_str(), stderr);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "foresight_can_probe: %s\n", e.what());
    return 1;
  }
}
