# The controller (ARCHITECTURE.md): real-time cycle, clocks, wait-free buffers between threads, latency
# histograms and the trace (latency.json and Chrome trace JSON through nlohmann-json).
# The only module that sees planner, perception and drivers together; nothing here includes sim_hil.

# MCAP recording (mcap.hpp): its own library on the standard library and zlib's crc32 alone, so a
# tool that only reads or writes run logs needs nothing else of the controller.
add_library(foresight_mcap src/mcap_reader.cpp src/mcap_writer.cpp)
add_library(foresight::mcap ALIAS foresight_mcap)
# On its own in a unity build, as anytime_mcts's planner.cpp (types of its anonymous namespace).
set_source_files_properties(src/mcap_writer.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(foresight_mcap PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_definitions(foresight_mcap PRIVATE FORESIGHT_VERSION="${PROJECT_VERSION}")
target_link_libraries(foresight_mcap PRIVATE $<BUILD_INTERFACE:foresight::compile_options> ZLIB::ZLIB)

find_path(FORESIGHT_READERWRITERQUEUE_INCLUDE readerwriterqueue/readerwriterqueue.h REQUIRED)
add_library(foresight_rt
  src/camera_observer.cpp
  src/clock.cpp
  src/control_cycle.cpp
  src/controller.cpp
  src/controller_profile.cpp
  src/cycle_thread.cpp
  src/decision.cpp
  src/latency_histogram.cpp
  src/latency_report.cpp
  src/mission.cpp
  src/prediction.cpp
  src/record_codec.cpp
  src/realtime.cpp
  src/robot_config.cpp
  src/run_recorder.cpp
  src/run_replay.cpp
  src/run_tap.cpp
  src/safety.cpp
  src/service_notify.cpp
  src/service_supervisor.cpp
  src/sim_link.cpp
  src/system_check.cpp
  src/system_judge.cpp
  src/trace.cpp)
add_library(foresight::rt ALIAS foresight_rt)
target_include_directories(foresight_rt PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<BUILD_INTERFACE:${FORESIGHT_READERWRITERQUEUE_INCLUDE}>)
find_package(Threads REQUIRED)
# FCL: the 3-D collision checks of each segment before it runs (rt/safety.hpp).
find_package(fcl REQUIRED)
target_link_libraries(foresight_rt
  PUBLIC foresight::drivers foresight::perception foresight::anytime_mcts foresight::mcap Threads::Threads
         nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:foresight::compile_options> fcl opencv_imgcodecs opencv_imgproc ZLIB::ZLIB)
