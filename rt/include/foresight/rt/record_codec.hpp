// The controller's inputs and decisions as JSON, for the run log (rt/run_recorder.hpp) and its
// replay: observations, plans and CAN frames. Every double is written so that reading it back
// gives the same bits (17 significant digits; non-finite values as the strings "inf", "-inf",
// "nan"), because a replay must hand the planner exactly what it saw. Not real-time: these
// allocate. A malformed message throws std::runtime_error naming the key.
#pragma once

#include "foresight/anytime_mcts/planner.hpp"
#include "foresight/drivers/can_frame.hpp"
#include "foresight/rt/observer.hpp"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>

namespace foresight::rt {

// An integer of a message: a JSON integer in [min, max], else std::runtime_error naming the key (a
// fraction or an out-of-range number has no exact value of the field's type).
std::int64_t IntegerFromJson(const nlohmann::json& j, const char* key, std::int64_t min, std::int64_t max);

nlohmann::json ObservationJson(const Observation& o);
Observation ObservationFromJson(const nlohmann::json& j);

// The plan and its search statistics but not its wall time (time_used_ms), which a replay of
// the same search does not reproduce.
nlohmann::json PlanJson(const anytime_mcts::Plan& plan);
anytime_mcts::Plan PlanFromJson(const nlohmann::json& j);

// {"id", "ext", "rtr", "err", "dlc", "data" (hex), "t_ns" (receive timestamp)}.
nlohmann::json CanFrameJson(const drivers::CanFrame& frame);
drivers::CanFrame CanFrameFromJson(const nlohmann::json& j);

}  // namespace foresight::rt
