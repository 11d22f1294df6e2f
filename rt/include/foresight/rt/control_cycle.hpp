// One control cycle of the controller (ros2_control's controller manager: read -> update ->
// write): RobotHardware::Read, the newest commands from the mission, MotionGenerator::Step, set
// points held to the joint limits and the tool workspace box, RobotHardware::Write, the robot
// state published to the mission; in lockstep, the plant on the other side of the bus is then
// advanced by one period. Runs on the cycle thread: after construction nothing here allocates,
// locks, logs or throws.
//
// Data: the hardware, the motion generator and the plant are owned elsewhere and must outlive
// this object; the command queue and the state buffer are its only links to other threads.
#pragma once

#include "foresight/drivers/motion.hpp"
#include "foresight/drivers/robot_hardware.hpp"
#include "foresight/rt/clock.hpp"
#include "foresight/rt/controller_profile.hpp"
#include "foresight/rt/cycle_thread.hpp"
#include "foresight/rt/run_tap.hpp"
#include "foresight/rt/spsc_queue.hpp"
#include "foresight/rt/triple_buffer.hpp"

#include <Eigen/Core>

#include <array>
#include <atomic>
#include <cstdint>

namespace foresight::rt {

// What the mission asks of the cycle. Primitives run in order after any queued before them.
struct ControlCommand {
  enum class Kind : std::uint8_t {
    kConfigure,   // bring the devices up (heartbeat, SDO script, NMT start)
    kActivate,    // enable the drives; the motion generator starts from the actual positions
    kRecover,     // fault reset, configure again, and enable once every device is back
    kMotion,      // queue `primitives[0, count)`
    kHold,        // drop queued motion and hold where the set point is
    kResetEStop,  // clear a latched e-stop (the drives need kActivate again)
  };
  static constexpr int kMaxPrimitives = 8;
  Kind kind = Kind::kHold;
  std::uint64_t id = 0;  // echoed in RobotState::command_done when its motion has finished
  std::array<drivers::Primitive, kMaxPrimitives> primitives{};
  int count = 0;
  std::int64_t observed_ns = -1;  // kMotion: capture time of the frame its plan used (end-to-end latency)
};

// The tool point's allowed box in the robot base frame: a set point that would take the tool
// point out of it is never sent (the arm holds and RobotState::setpoint_refused latches until
// kHold); a tool that starts outside may move in.
struct ToolBox {
  Eigen::Vector3d min_m{0.15, -0.45, 0.0};
  Eigen::Vector3d max_m{0.85, 0.45, 0.60};
  bool Contains(const Eigen::Vector3d& p) const {
    return (p.array() >= min_m.array()).all() && (p.array() <= max_m.array()).all();
  }
};

// The cycle's rule for a set point step from `held` to `next`: a set point outside the joint
// limits, or one that would take the tool point out of the box (a start outside may move in), is
// never sent. The mission applies the same rule to a motion before it sends it.
struct SetpointCheck {
  bool refused = false;
  int joint = -1;  // the (last) joint past its limit; -1: the tool box
};
SetpointCheck CheckSetpoint(const drivers::Ur5eKinematics& kinematics, const ToolBox& box,
                            const drivers::JointVector& held, const drivers::JointVector& next);

// What the cycle publishes every period.
struct RobotState {
  std::int64_t cycle = 0;
  std::int64_t time_ns = 0;
  drivers::JointVector q_actual_rad = drivers::JointVector::Zero();
  drivers::JointVector q_command_rad = drivers::JointVector::Zero();
  Eigen::Vector3d p_BT_m = Eigen::Vector3d::Zero();  // tool point of the actual joints
  drivers::GripperStatus gripper{};
  drivers::LifecycleState arm = drivers::LifecycleState::kUnconfigured;
  drivers::LifecycleState gripper_state = drivers::LifecycleState::kUnconfigured;
  drivers::MotionStatus motion = drivers::MotionStatus::kIdle;
  drivers::MotionError motion_error = drivers::MotionError::kNone;
  std::uint64_t command_done = 0;  // the last motion command whose primitives all finished
  bool arm_stopped = false;        // the hardware holds after a fault
  bool estop_latched = false;
  bool setpoint_refused = false;
  int refused_joint = -1;  // with setpoint_refused: the joint past its limit; -1: the tool box
  drivers::FaultRecord fault{};
  std::uint64_t commands_dropped = 0;  // motion commands refused: the generator's queue was full
};

// Stands on the other side of the bus in lockstep (drive emulators, a simulator): advanced to the
// end of each cycle after Write. Null on the robot.
class LockstepPlant {
 public:
  virtual ~LockstepPlant() = default;
  virtual void AdvanceTo(std::int64_t now_ns) = 0;
};

struct ControlConfig {
  ToolBox tool_box{};
  double gripper_force_n = 40.0;  // for kOpenGripper (moving freely)
};

class ControlCycle final : public CycleTask {
 public:
  ControlCycle(drivers::RobotHardware& hardware, drivers::MotionGenerator& motion,
               const drivers::Ur5eKinematics& kinematics, SpscQueue<ControlCommand>& commands,
               TripleBuffer<RobotState>& state, const ControlConfig& config = {}, LockstepPlant* plant = nullptr);

  void Cycle(const CycleTiming& timing) override;

  // From any thread (a signal handler included): latch an e-stop; the next cycle stops the arm.
  void RequestEStop() { estop_request_.store(true, std::memory_order_relaxed); }
  // Lockstep: hold this clock at the end of every cycle whose state changed in a way the mission
  // waits for (a command done, a lifecycle transition, a stop, a fault, a refusal).
  void SetLockstepClock(VirtualClock* clock) { lockstep_ = clock; }
  // Where the cycle's latencies and trace go (rt/controller_profile.hpp): wake-up, compute, CAN
  // receive to send (newest arrival from `transport`), end to end. Set before the thread starts;
  // both must outlive it. Null: nothing is recorded.
  void SetProfile(ControllerProfile* profile, const TappedTransport* transport) {
    profile_ = profile;
    transport_ = transport;
  }

 private:
  void TakeCommands(std::int64_t now_ns);
  void Update();
  void Publish(const CycleTiming& timing);
  void Measure(const CycleTiming& timing, std::int64_t work_start_ns, std::int64_t work_end_ns,
               std::uint64_t rx_before);
  static bool MissionEvent(const RobotState& before, const RobotState& after);
  void FinishRecovery();

  drivers::RobotHardware& hardware_;
  drivers::MotionGenerator& motion_;
  const drivers::Ur5eKinematics& kinematics_;
  SpscQueue<ControlCommand>& commands_;
  TripleBuffer<RobotState>& state_;
  ControlConfig config_;
  LockstepPlant* plant_;
  VirtualClock* lockstep_ = nullptr;
  RobotState published_{};   // the previous cycle's state, for MissionEvent
  bool hold_ = false;        // this cycle ends with the lockstep clock held
  bool recovering_ = false;  // kRecover taken; the devices are not all enabled again yet
  ControllerProfile* profile_ = nullptr;
  const TappedTransport* transport_ = nullptr;
  std::int64_t motion_observed_ns_ = -1;  // the newest motion command's frame, until its first set point
  std::atomic<bool> estop_request_{false};
  bool estop_latched_ = false;
  bool setpoint_refused_ = false;
  int refused_joint_ = -1;
  bool was_active_ = false;
  std::uint64_t pending_id_ = 0, done_id_ = 0, dropped_ = 0;
  drivers::MotionOutput last_{};
};

}  // namespace foresight::rt
