// Where the controller's view of the table comes from: perception on camera frames on the robot,
// the simulator's ground truth or rendered frames in simulation. The mission asks for the first
// observation taken after a moment (the arm out of view, the scene settled); how it is made is
// the observer's business.
#pragma once

#include "foresight/models/world_state.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace foresight::rt {

struct Observation {
  models::PlanarWorld world;
  std::int64_t capture_ns = 0;  // when the frame was taken, on the controller's clock
  bool target_found = false;
  bool target_held = false;  // the target is off the table, between the fingers (after a lift)
  std::string problem;       // why the target was not found, when it was not
  // Per object, its identity across observations (a perception track id), by index of `world`.
  // Empty: the index is the identity (the simulator's ground truth). Below 0: untracked, the
  // same as no other object.
  std::vector<int> object_ids;
};

// Object i's identity in `o` (Observation::object_ids; an index past the list: untracked).
inline int ObjectId(const Observation& o, int i) {
  if (o.object_ids.empty()) return i;
  const auto k = static_cast<std::size_t>(i);
  return k < o.object_ids.size() ? o.object_ids[k] : -1;
}

class Observer {
 public:
  virtual ~Observer() = default;
  // The first observation whose frame was taken at or after `not_before_ns`. Not real-time: it may
  // block, allocate and throw (std::runtime_error naming the camera and the problem).
  virtual Observation Observe(std::int64_t not_before_ns) = 0;
};

}  // namespace foresight::rt
