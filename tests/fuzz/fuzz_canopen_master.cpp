// CAN frames into the CANopen master and the CiA 402 state machines (drivers/canopen_master.hpp,
// robot_hardware.hpp, cia402.hpp, canopen_codec.hpp), on the virtual bus in virtual time with
// config/drives.yaml. The input is a setup byte and then a script of steps:
//   setup: bit 0 the drive emulators answer on the bus too; bit 1 watch the e-stop id 0x010;
//          bits 2..5 bus faults (drop, corrupt, reorder, delay); the next byte seeds the bus.
//   step:  op % 8 = 0 raw frame (11- or 29-bit id, remote), 1 a frame of a configured node's
//          function (TPDO 1..4, heartbeat, EMCY, SDO response), 2 run 1..16 cycles,
//          3 lifecycle request, 4 arm set points, 5 gripper command, 6 bus-off / TX blocked,
//          7 error frame.
// Every frame sent also goes through the pure decoders and a lone Cia402Drive.
#include "fuzz_support.hpp"
#include "fuzz_targets.hpp"

#include "foresight/drivers/canopen_codec.hpp"
#include "foresight/drivers/cia402.hpp"
#include "foresight/drivers/device_config.hpp"
#include "foresight/drivers/robot_hardware.hpp"
#include "foresight/drivers/virtual_can_bus.hpp"
#include "foresight/sim_hil/drive_emulator.hpp"

#include <array>
#include <cstdint>
#include <optional>

namespace foresight::fuzz {
namespace {

constexpr int kMaxCyclesPerInput = 600;  // a bring-up, a fault and a recovery; about 10 ms an input
constexpr std::uint32_t kEStopId = 0x010;
constexpr std::array<std::uint32_t, 7> kNodeFunctionBase = {
    0x180, 0x280, 0x380, 0x480, drivers::kHeartbeatBase, drivers::kEmcyBase, drivers::kSdoTxBase};

const drivers::DeviceConfig& Config() {
  static const drivers::DeviceConfig config = drivers::LoadDeviceConfig(ConfigDir() / "drives.yaml");
  return config;
}

drivers::VirtualBusFaults FaultsFrom(std::uint8_t setup) {
  drivers::VirtualBusFaults f;
  if ((setup & 0x04) != 0) f.drop_probability = 0.05;
  if ((setup & 0x08) != 0) f.corrupt_probability = 0.05;
  if ((setup & 0x10) != 0) f.reorder_probability = 0.05;
  if ((setup & 0x20) != 0) f.delay_ns = 1'000'000;
  return f;
}

// The frame's data: a length 0..8 and that many bytes from the input.
void FillData(ByteStream& in, drivers::CanFrame& frame) {
  frame.dlc = static_cast<std::uint8_t>(in.U8() % 9);
  for (std::size_t i = 0; i < frame.dlc; ++i) frame.data[i] = in.U8();
}

// Every pure decoder on one frame, and a lone master-side CiA 402 drive on its first two bytes.
void DecodeAlone(const drivers::CanFrame& frame, drivers::Cia402Drive& lone_drive) {
  (void)drivers::DecodeNmt(frame);
  (void)drivers::DecodeHeartbeat(frame);
  if (const auto emcy = drivers::DecodeEmergency(frame)) (void)drivers::EmergencyCodeName(emcy->error_code);
  if (const auto sdo = drivers::DecodeSdoRequest(frame)) (void)drivers::SdoAbortText(sdo->value);
  if (const auto sdo = drivers::DecodeSdoResponse(frame)) (void)drivers::SdoAbortText(sdo->value);
  for (const drivers::NodeConfig& node : Config().nodes) {
    for (const auto* mappings : {&node.rpdos, &node.tpdos}) {
      for (const drivers::PdoMapping& m : *mappings) {
        drivers::DriveProcessData d;
        if (drivers::UnpackPdo(m, frame, d) && !(drivers::PackPdo(m, d) == frame)) {
          Finding("canopen: PackPdo(UnpackPdo(frame)) differs from the frame");
        }
      }
    }
  }
  const auto statusword = static_cast<std::uint16_t>(frame.data[0] | (frame.data[1] << 8));
  lone_drive.SetGoal(static_cast<drivers::Cia402Drive::Goal>(frame.data[2] % 3));
  if ((frame.data[3] & 1) != 0) lone_drive.RequestFaultReset();
  const std::uint16_t controlword = lone_drive.Update(statusword);
  (void)drivers::Cia402StateName(drivers::NextDeviceState(
      drivers::DecodeStatusword(statusword), controlword,
      static_cast<std::uint16_t>(frame.data[4] | (frame.data[5] << 8)), (frame.data[6] & 1) != 0));
}

// The bus, the controller's hardware interface on one port, optionally the drive emulators on
// another, and the fuzzer's own port.
class Rig {
 public:
  explicit Rig(std::uint8_t setup, std::uint8_t seed)
      : bus_(drivers::VirtualBusOptions{.seed = seed}),
        master_port_(bus_.AddPort()),
        fuzz_port_(bus_.AddPort()),
        hardware_(Config(), master_port_),
        period_ns_(Config().bus.CyclePeriodNs()) {
    bus_.SetFaults(FaultsFrom(setup));
    if ((setup & 0x01) != 0) drives_.emplace(Config(), bus_.AddPort());
    if ((setup & 0x02) != 0) hardware_.WatchEStopId(kEStopId);
  }

  // Runs the script until the input or the cycle budget is used up.
  void Run(ByteStream& in) {
    while (!in.empty() && cycles_ < kMaxCyclesPerInput) Step(in);
    Cycles(8);  // let the last frames arrive
    (void)hardware_.DescribeFault(hardware_.first_fault());
    for (int node = 0; node < hardware_.num_nodes(); ++node) (void)hardware_.DescribeFault(hardware_.node_fault(node));
  }

 private:
  void Step(ByteStream& in) {
    const std::uint8_t op = in.U8();
    switch (op % 8) {
      case 0:
        SendRaw(in, op);
        break;
      case 1:
        SendNodeFunction(in);
        break;
      case 2:
        Cycles(1 + in.U8() % 16);
        break;
      case 3:
        Lifecycle(in.U8());
        break;
      case 4:
        ArmTargets(in);
        break;
      case 5:
        Gripper(in);
        break;
      case 6:
        BusState(in.U8());
        break;
      default:
        SendError(in);
        break;
    }
  }

  void Send(const drivers::CanFrame& frame) {
    DecodeAlone(frame, lone_drive_);
    (void)fuzz_port_.Send(frame);
  }

  void SendRaw(ByteStream& in, std::uint8_t op) {
    drivers::CanFrame f;
    f.extended = (op & 0x08) != 0;
    f.remote = (op & 0x10) != 0;
    const std::uint32_t low = in.U16();
    const std::uint32_t high = f.extended ? in.U16() : 0u;
    f.id = (low | high << 16) & (f.extended ? drivers::kMaxExtendedId : drivers::kMaxStandardId);
    FillData(in, f);
    Send(f);
  }

  void SendNodeFunction(ByteStream& in) {
    const std::uint8_t selector = in.U8();
    const auto& nodes = Config().nodes;
    drivers::CanFrame f;
    f.id = kNodeFunctionBase[selector % kNodeFunctionBase.size()] + nodes[in.U8() % nodes.size()].node_id;
    FillData(in, f);
    Send(f);
  }

  void SendError(ByteStream& in) {
    drivers::CanFrame f;
    f.error = true;
    f.id = in.U16() & 0x1FFF;  // SocketCAN error classes (CAN_ERR_MASK)
    FillData(in, f);
    Send(f);
  }

  void Lifecycle(std::uint8_t which) {
    switch (which % 6) {
      case 0:
        hardware_.Configure(now_ns_);
        break;
      case 1:
        hardware_.Activate();
        break;
      case 2:
        hardware_.Deactivate();
        break;
      case 3:
        hardware_.Recover(now_ns_);
        break;
      default:
        hardware_.QuickStop(which % 6 == 4);
        break;
    }
  }

  // Set points near the commanded ones (steps of up to 0.127 rad: some within the limit, some not).
  void ArmTargets(ByteStream& in) {
    drivers::JointVector q = hardware_.arm_commanded_rad();
    for (int j = 0; j < drivers::kArmJoints; ++j) q[j] += 1e-3 * static_cast<std::int8_t>(in.U8());
    hardware_.SetArmTargets(q);
  }

  void Gripper(ByteStream& in) {
    const double opening_mm = in.U8() * (85.0 / 255.0);
    hardware_.CommandGripper(opening_mm, in.U8());
  }

  void BusState(std::uint8_t which) {
    if ((which & 1) != 0) bus_.SetBusOff((which & 2) != 0);
    fuzz_port_.SetTxBlocked((which & 4) != 0);
  }

  // Control cycles as the controller runs them: read, write, then the bus and the drives in 4 sub-steps.
  void Cycles(int count) {
    for (int i = 0; i < count; ++i, ++cycles_) {
      (void)hardware_.Read(now_ns_);
      (void)hardware_.TakeEStopFrame();
      (void)hardware_.Write();
      for (int k = 1; k <= 4; ++k) {
        const std::int64_t t = now_ns_ + k * period_ns_ / 4;
        bus_.AdvanceTo(t);
        if (drives_) drives_->Step(t);
      }
      now_ns_ += period_ns_;
      CheckOutputs();
    }
  }

  // The set points sent to the drives stay finite whatever arrived.
  void CheckOutputs() const {
    if (!hardware_.arm_commanded_rad().allFinite()) Finding("canopen: non-finite arm set point");
  }

  drivers::VirtualCanBus bus_;
  drivers::VirtualCanPort& master_port_;
  drivers::VirtualCanPort& fuzz_port_;
  drivers::RobotHardware hardware_;
  std::optional<sim_hil::DriveEmulatorSet> drives_;
  drivers::Cia402Drive lone_drive_;
  std::int64_t period_ns_;
  std::int64_t now_ns_ = 0;
  int cycles_ = 0;
};

}  // namespace

int FuzzCanopenMaster(const std::uint8_t* data, std::size_t size) {
  ByteStream in(data, size);
  const std::uint8_t setup = in.U8();
  Rig rig(setup, in.U8());
  rig.Run(in);
  return 0;
}

}  // namespace foresight::fuzz
