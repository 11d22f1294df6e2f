#include "foresight/drivers/gripper_drive.hpp"

#include "foresight/drivers/cia402.hpp"

#include <algorithm>
#include <cmath>

namespace foresight::drivers {

void GripperDrive::Command(double opening_mm, double force_limit_n) {
  const double target = std::clamp(opening_mm, 0.0, config_.stroke_mm);
  closing_ = target < status_.opening_mm;
  target_mm_ = target;
  force_n_ = std::clamp(force_limit_n, 0.0, config_.rated_force_n);
  new_set_point_ = true;
  status_.grasp_detected = false;
  status_.target_reached = false;
  still_cycles_ = 0;
}

void GripperDrive::Hold() {
  // Fingers on an object keep squeezing it; otherwise stop where they are.
  if (status_.grasp_detected) return;
  target_mm_ = status_.opening_mm;
  closing_ = false;
  new_set_point_ = true;
}

std::uint16_t GripperDrive::Update(const DriveProcessData& feedback, bool enabled, DriveProcessData& command) {
  // Feedback in mm and N.
  status_.opening_mm = feedback.position_actual / config_.counts_per_mm;
  status_.force_n = std::abs(feedback.torque_actual) * 1e-3 * config_.rated_force_n;
  const bool acknowledged = (feedback.statusword & statusword::kSetPointAcknowledge) != 0;
  const double step_mm = std::abs(status_.opening_mm - last_opening_mm_);
  last_opening_mm_ = status_.opening_mm;
  still_cycles_ = step_mm < 0.02 ? still_cycles_ + 1 : 0;
  status_.moving = still_cycles_ < config_.settle_cycles;

  if (!enabled) {
    // Not enabled: keep the target on the fingers so enabling moves nothing.
    target_mm_ = status_.opening_mm;
    new_set_point_ = false;
    handshake_high_ = false;
    command.target_position = feedback.position_actual;
    command.max_torque = 0;
    return 0;
  }
  command.target_position = static_cast<std::int32_t>(std::lround(target_mm_ * config_.counts_per_mm));
  command.max_torque = static_cast<std::uint16_t>(std::lround(force_n_ / config_.rated_force_n * 1000.0));

  // Set-point handshake: raise bit 4 with the target, drop it once the drive acknowledges.
  if (handshake_high_ && acknowledged) {
    handshake_high_ = false;
  } else if (!handshake_high_ && new_set_point_ && !acknowledged) {
    handshake_high_ = true;
    new_set_point_ = false;
  }
  // Outcome of the latest set point once it is in the drive.
  if (!handshake_high_ && !new_set_point_) {
    status_.target_reached = (feedback.statusword & statusword::kTargetReached) != 0;
    const bool stopped_short = !status_.moving && status_.opening_mm > target_mm_ + config_.grasp_margin_mm;
    if (closing_ && stopped_short && !status_.grasp_detected) {
      status_.grasp_detected = true;
      status_.object_width_mm = status_.opening_mm;
    }
  }
  return handshake_high_ ? controlword::kNewSetPoint : 0;
}

}  // namespace foresight::drivers
