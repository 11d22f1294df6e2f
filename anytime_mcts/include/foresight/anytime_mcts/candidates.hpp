// Candidate pushes for a planar state, generated the published way (docs/published-setup.md, the
// published push): per object, 4 pushes along its principal axes and pushes from points on its
// contour, each aimed at the object's centre, the start moved outward until the gripper clears
// every object; starts outside the workspace are dropped; optionally a push that continues the
// previous one. Each direction is offered at every configured length.
#pragma once

#include "foresight/models/push_model.hpp"

#include <array>
#include <cstdint>

namespace foresight::anytime_mcts {

struct CandidateConfig {
  int contour_points = 12;                                    // per object, besides the 4 principal axes
  std::array<double, 4> lengths_m = {0.05, 0.10, 0.15, 0.0};  // zeros are unused slots
  double clearance_m = 0.002;                                 // gap kept between the descending gripper and objects
  double max_backoff_m = 0.12;
  double push_height_m = 0.01;
  // Only pushes on objects whose centre lies within near_target_m of the target's: far objects
  // cannot change whether the target can be grasped.
  bool target_only_pushes = true;
  double near_target_m = 0.12;
};

struct Candidate {
  models::Push push;
  std::int16_t object = -1;  // the object it is aimed at (-1: a continuation)
  std::int16_t kind = 0;     // 0 principal axis, 1 contour point, 2 continuation
};

inline constexpr int kMaxCandidates = 2048;

struct CandidateList {
  std::array<Candidate, kMaxCandidates> items;
  int size = 0;
};

// Generates into *out (cleared first). Allocation-free. `previous` (may be null) is the push that
// led to this state; its continuation from where it ended is offered first.
void GenerateCandidates(const models::PushModel& model, const models::PlanarState& state, const CandidateConfig& config,
                        const models::Push* previous, CandidateList* out);

}  // namespace foresight::anytime_mcts
