# Whole-capability benchmarks run by `foresight bench ...` (they print figures; never tests).
add_library(foresight_bench
  src/calibration.cpp
  src/can_bench.cpp
  src/model_bench.cpp
  src/perception_bench.cpp
  src/planner_bench.cpp
  src/push_dataset.cpp
  src/retrieval.cpp
  src/sim_bench.cpp
  src/stats.cpp)
add_library(foresight::bench ALIAS foresight_bench)
target_include_directories(foresight_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(foresight_bench
  PUBLIC foresight::sim_hil foresight::anytime_mcts nlohmann_json::nlohmann_json
  PRIVATE foresight::compile_options)
target_link_libraries(foresight_bench PUBLIC foresight::drivers)
target_link_libraries(foresight_bench PUBLIC foresight::perception)
