# Whole-capability benchmarks run by `foresight bench ...` (they print figures; never tests).
add_library(foresight_bench
  src/calibration.cpp
  src/camera_calibration_sim.cpp
  src/can_bench.cpp
  src/controller_episode.cpp
  src/hil_simulator.cpp
  src/matching.cpp
  src/model_bench.cpp
  src/perception_bench.cpp
  src/planner_bench.cpp
  src/push_dataset.cpp
  src/replay_bench.cpp
  src/retrieval.cpp
  src/rt_bench.cpp
  src/sim_bench.cpp
  src/sim_robot.cpp
  src/soak.cpp
  src/summary.cpp
  src/stats.cpp)
add_library(foresight::bench ALIAS foresight_bench)
target_include_directories(foresight_bench PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foresight_bench
  PUBLIC foresight::sim_hil foresight::anytime_mcts nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:foresight::compile_options>)
target_link_libraries(foresight_bench PUBLIC foresight::drivers)
target_link_libraries(foresight_bench PUBLIC foresight::perception foresight::rt)

# Google Benchmark micro-benchmarks of the model's hot calls (profiling; not the reported figures).
find_package(benchmark REQUIRED)
add_executable(foresight_micro micro/model_micro.cpp)
target_link_libraries(foresight_micro PRIVATE foresight::bench benchmark::benchmark $<BUILD_INTERFACE:foresight::compile_options>)
target_compile_definitions(foresight_micro PRIVATE FORESIGHT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
