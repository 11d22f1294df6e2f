# The controller (ARCHITECTURE.md): real-time cycle, clocks, wait-free buffers between threads, latency
# histograms and the trace (latency.json and Chrome trace JSON through nlohmann-json).
# The only module that sees planner, perception and drivers together; nothing here includes sim_hil.
find_path(FORESIGHT_READERWRITERQUEUE_INCLUDE readerwriterqueue/readerwriterqueue.h REQUIRED)
add_library(foresight_rt
  src/camera_observer.cpp
  src/clock.cpp
  src/control_cycle.cpp
  src/controller.cpp
  src/cycle_thread.cpp
  src/decision.cpp
  src/latency_histogram.cpp
  src/latency_report.cpp
  src/mission.cpp
  src/prediction.cpp
  src/realtime.cpp
  src/robot_config.cpp
  src/safety.cpp
  src/trace.cpp)
add_library(foresight::rt ALIAS foresight_rt)
target_include_directories(foresight_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${FORESIGHT_READERWRITERQUEUE_INCLUDE})
find_package(Threads REQUIRED)
# FCL: the 3-D collision checks of each segment before it runs (rt/safety.hpp).
find_package(fcl REQUIRED)
target_link_libraries(foresight_rt
  PUBLIC foresight::drivers foresight::perception foresight::anytime_mcts Threads::Threads
  PRIVATE foresight::compile_options fcl nlohmann_json::nlohmann_json)
