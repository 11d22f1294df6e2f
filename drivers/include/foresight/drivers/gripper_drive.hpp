// The gripper on a CiA 402 drive in profile position mode: opening in mm (0 closed, stroke open),
// a force limit through max torque (0x6072), the set-point handshake (controlword bit 4,
// statusword bit 12), and grasp detection: the fingers stopped short of the commanded closure.
// Pure and allocation-free; one thread.
#pragma once

#include "foresight/drivers/canopen_codec.hpp"
#include "foresight/drivers/device_config.hpp"

#include <cstdint>

namespace foresight::drivers {

struct GripperStatus {
  double opening_mm = 0.0;
  double force_n = 0.0;  // from torque actual, scaled by the rated force
  bool moving = false;
  bool target_reached = false;   // statusword bit 10 on the latest set point
  bool grasp_detected = false;   // stopped more than grasp_margin_mm short of a closing target
  double object_width_mm = 0.0;  // opening where the grasp stopped
};

class GripperDrive {
 public:
  explicit GripperDrive(const GripperConfig& config) : config_(config) {}

  // New target: opening clamped to [0, stroke_mm], force to [0, rated_force_n]. RT-safe.
  void Command(double opening_mm, double force_limit_n);
  // Holds where the fingers are now, or keeps squeezing a detected grasp (used when the arm stops).
  void Hold();

  // Per cycle, given the drive's feedback: writes target position and max torque into
  // `command` and returns the profile-position controlword bits to OR into the state command.
  // While `enabled` is false the target tracks the actual opening (no jump on enable).
  std::uint16_t Update(const DriveProcessData& feedback, bool enabled, DriveProcessData& command);

  const GripperStatus& status() const { return status_; }
  double commanded_opening_mm() const { return target_mm_; }

 private:
  GripperConfig config_;
  GripperStatus status_;
  double target_mm_ = 0.0;
  double force_n_ = 0.0;
  double last_opening_mm_ = 0.0;
  int still_cycles_ = 0;
  bool new_set_point_ = false;   // a target waits to be handed over
  bool handshake_high_ = false;  // bit 4 is up, waiting for the acknowledge
  bool closing_ = false;
};

}  // namespace foresight::drivers
