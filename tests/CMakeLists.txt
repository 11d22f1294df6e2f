# Test support: allocation counting (replaces global operator new/delete in every test binary).
add_library(foresight_test_support STATIC support/alloc_counter.cpp)
add_library(foresight::test_support ALIAS foresight_test_support)
target_include_directories(foresight_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(foresight_test_support PRIVATE foresight::compile_options)
# The source tree's config/ (test_files.hpp SourceConfigFile): tests never read an installed copy.
target_compile_definitions(foresight_test_support PUBLIC FORESIGHT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
# One precompiled header for every test (foresight_add_test reuses it): gtest, Eigen and OpenCV's
# core are parsed once instead of in each test's translation unit. Every test sees their include
# directories through test_support, so a compiler that cannot use the PCH reads the headers
# (OpenCV's only: a test that does not use OpenCV does not link or load it).
target_link_libraries(foresight_test_support PUBLIC GTest::gtest Eigen3::Eigen)
target_include_directories(foresight_test_support SYSTEM PUBLIC $<TARGET_PROPERTY:opencv_core,INTERFACE_INCLUDE_DIRECTORIES>)
add_library(foresight_test_pch STATIC support/test_pch.cpp)
target_link_libraries(foresight_test_pch PRIVATE foresight::test_support foresight::compile_options)
target_precompile_headers(foresight_test_pch PRIVATE <gtest/gtest.h> <Eigen/Core> <opencv2/core.hpp> <algorithm>
                          <cstdint> <filesystem> <map> <memory> <optional> <string> <vector>)

foresight_add_test(NAME models_geometry_test SOURCES models/geometry_test.cpp LIBS foresight::models)
foresight_add_test(NAME models_shapes_test SOURCES models/shapes_test.cpp LIBS foresight::models)
foresight_add_test(NAME models_data_files_test SOURCES models/data_files_test.cpp LIBS foresight::models)
foresight_add_test(NAME sim_hil_scenario_test SOURCES sim_hil/scenario_test.cpp LIBS foresight::sim_hil)
foresight_add_test(NAME sim_hil_reference_world_test SOURCES sim_hil/reference_world_test.cpp LIBS foresight::sim_hil)
foresight_add_test(NAME sim_hil_rgbd_camera_test SOURCES sim_hil/rgbd_camera_test.cpp LIBS foresight::sim_hil)
foresight_add_test(NAME sim_hil_block_meshes_test SOURCES sim_hil/block_meshes_test.cpp LIBS foresight::sim_hil)
foresight_add_test(NAME models_world_state_test SOURCES models/world_state_test.cpp LIBS foresight::models)
foresight_add_test(NAME sim_hil_ground_truth_test SOURCES sim_hil/ground_truth_test.cpp LIBS foresight::sim_hil)
foresight_add_test(NAME sim_hil_dense_generator_test SOURCES sim_hil/dense_generator_test.cpp LIBS foresight::sim_hil)

# drivers: codecs, transports, CANopen master, CiA 402, kinematics, motion (virtual time).
foreach(_t can_frame can_transport virtual_can_bus cannelloni canopen_codec cia402 device_config bus_load sdo_client
           fault_transport counted_transport
           ur5e_kinematics motion gripper_drive)
  foresight_add_test(NAME drivers_${_t}_test SOURCES drivers/${_t}_test.cpp LIBS foresight::drivers)
endforeach()
foreach(_t canopen_master robot_hardware)
  foresight_add_test(NAME drivers_${_t}_test SOURCES drivers/${_t}_test.cpp LIBS foresight::drivers foresight::sim_hil)
endforeach()
foresight_add_test(NAME sim_hil_drive_emulator_test SOURCES sim_hil/drive_emulator_test.cpp LIBS foresight::sim_hil)
add_subdirectory(kernel)
add_subdirectory(install)
foresight_add_test(NAME models_push_model_test SOURCES models/push_model_test.cpp LIBS foresight::models)
foresight_add_test(NAME models_push_params_test SOURCES models/push_params_test.cpp LIBS foresight::models)
foresight_add_test(NAME models_grasp_evaluator_test SOURCES models/grasp_evaluator_test.cpp LIBS foresight::models)
foresight_add_test(NAME anytime_mcts_candidates_test SOURCES anytime_mcts/candidates_test.cpp LIBS foresight::anytime_mcts)
foresight_add_test(NAME anytime_mcts_planner_factory_test SOURCES anytime_mcts/planner_factory_test.cpp LIBS foresight::anytime_mcts)
# perception: one test per public header; frames.hpp renders frames with the reference camera.
foreach(_header rgbd_input point_cloud table_plane heightmap foreground segmentation instance_fit target tracking pipeline overlay)
  foresight_add_test(NAME perception_${_header}_test SOURCES perception/${_header}_test.cpp
                     LIBS foresight::perception foresight::sim_hil)
endforeach()
foresight_add_test(NAME perception_flush_neighbours_test SOURCES perception/flush_neighbours_test.cpp
                   LIBS foresight::perception foresight::sim_hil)
foresight_add_test(NAME perception_camera_calibration_test SOURCES perception/camera_calibration_test.cpp
                   LIBS foresight::perception foresight::sim_hil foresight::bench)
foresight_add_test(NAME perception_camera_source_test SOURCES perception/camera_source_test.cpp
                   LIBS foresight::perception foresight::sim_hil opencv_imgcodecs opencv_imgproc)
foresight_add_test(NAME perception_shm_camera_test SOURCES perception/shm_camera_test.cpp
                   LIBS foresight::perception foresight::sim_hil opencv_imgcodecs opencv_imgproc LABELS threaded)
foresight_add_test(NAME anytime_mcts_planner_test SOURCES anytime_mcts/planner_test.cpp LIBS foresight::anytime_mcts
                   LABELS threaded)
foresight_add_test(NAME anytime_mcts_thread_pool_test SOURCES anytime_mcts/thread_pool_test.cpp LIBS foresight::anytime_mcts
                   LABELS threaded)
# bench: the figures' code (statistics, IoU matching, the retrieval summary and episode runner).
foreach(_t stats matching summary)
  foresight_add_test(NAME bench_${_t}_test SOURCES bench/${_t}_test.cpp LIBS foresight::bench)
endforeach()
foresight_add_test(NAME bench_retrieval_test SOURCES bench/retrieval_test.cpp LIBS foresight::bench)
# bench rt's pure parts: the cyclictest histogram parser, percentiles, the paired block bootstrap.
foresight_add_test(NAME rt_bench_test SOURCES bench/rt_bench_test.cpp LIBS foresight::bench)
# Episodes through the controller against the simulated robot (lockstep; threads: cycle + mission).
foresight_add_test(NAME bench_sim_robot_test SOURCES bench/sim_robot_test.cpp LIBS foresight::bench LABELS threaded)
# Record and replay of an episode through the controller (rt/run_recorder.hpp, rt/run_replay.hpp);
# one process, so that the replay tests share one recorded episode.
foresight_add_test(NAME rt_run_replay_test SOURCES rt/run_replay_test.cpp LIBS foresight::bench LABELS threaded
                   ONE_PROCESS)
# rt: clocks, wait-free buffers, the cycle thread (virtual time).
foreach(_t clock triple_buffer spsc_queue cycle_thread)
  foresight_add_test(NAME rt_${_t}_test SOURCES rt/${_t}_test.cpp LIBS foresight::rt LABELS threaded)
endforeach()
foresight_add_test(NAME rt_camera_observer_test SOURCES rt/camera_observer_test.cpp LIBS foresight::rt foresight::sim_hil
                   LABELS threaded)
foresight_add_test(NAME rt_safety_test SOURCES rt/safety_test.cpp LIBS foresight::rt)
foresight_add_test(NAME rt_realtime_test SOURCES rt/realtime_test.cpp LIBS foresight::rt)
# MCAP recording: round trip, cut and damaged files, unknown records (zlib for the expected CRCs).
foresight_add_test(NAME rt_mcap_test SOURCES rt/mcap_test.cpp LIBS foresight::mcap ZLIB::ZLIB)
# The same files read by the reference TypeScript reader, @mcap/core (tests/mcap/, skipped without node).
add_executable(mcap_sample_writer rt/mcap_sample_writer.cpp)
target_link_libraries(mcap_sample_writer PRIVATE foresight::mcap foresight::compile_options)
target_compile_definitions(mcap_sample_writer PRIVATE FORESIGHT_VERSION="${PROJECT_VERSION}")
add_test(NAME rt_mcap_typescript_reader
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/mcap/check_mcap.sh $<TARGET_FILE:mcap_sample_writer>
                 ${CMAKE_CURRENT_BINARY_DIR}/mcap_sample.mcap)
set_tests_properties(rt_mcap_typescript_reader PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
foresight_add_test(NAME rt_robot_config_test SOURCES rt/robot_config_test.cpp LIBS foresight::rt)
foresight_add_test(NAME rt_system_check_test SOURCES rt/system_check_test.cpp LIBS foresight::rt)
foresight_add_test(NAME rt_service_supervisor_test SOURCES rt/service_supervisor_test.cpp LIBS foresight::rt LABELS threaded)
foresight_add_test(NAME rt_record_codec_test SOURCES rt/record_codec_test.cpp LIBS foresight::rt)
# The control cycle against emulated drives (tests may use sim_hil; rt itself does not).
foreach(_t control_cycle mission)
  foresight_add_test(NAME rt_${_t}_test SOURCES rt/${_t}_test.cpp LIBS foresight::rt foresight::sim_hil LABELS threaded)
endforeach()
# rt: the latency recorder and the trace; the histogram and ring tests run a writer and a reader thread.
foreach(_t latency_histogram trace)
  foresight_add_test(NAME rt_${_t}_test SOURCES rt/${_t}_test.cpp LIBS foresight::rt LABELS threaded)
endforeach()
target_link_libraries(rt_trace_test PRIVATE nlohmann_json::nlohmann_json)
foresight_add_test(NAME rt_latency_report_test SOURCES rt/latency_report_test.cpp LIBS foresight::rt)
# foresight calibrate-camera: from simulated marker frames and from the same frames on disk.
add_test(NAME calibrate_camera_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/perception/calibrate_camera_cli.sh $<TARGET_FILE:foresight>
                 ${CMAKE_CURRENT_BINARY_DIR}/calibrate-camera)
set_tests_properties(calibrate_camera_cli PROPERTIES LABELS unit TIMEOUT 120)
# Wireshark's CANopen dissector (tshark) judges a recorded run's CAN traffic (skipped without tshark).
add_test(NAME canopen_wireshark_judge
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/can/wireshark_judges_canopen.sh $<TARGET_FILE:foresight>
                 ${PROJECT_SOURCE_DIR}/sim_hil/scenarios/vft/simple/testo01.txt ${CMAKE_CURRENT_BINARY_DIR}/can-judge)
set_tests_properties(canopen_wireshark_judge PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 300)
# Hardware in the loop: foresight sim-hil and foresight run --lockstep as two processes over CAN
# over UDP (loopback), each against the in-process twin of the same trial (tests/hil/).
add_test(NAME hil_udp_simple_scene
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil/two_processes.sh $<TARGET_FILE:foresight> ${PROJECT_SOURCE_DIR}/config/sim.yaml
                 ${PROJECT_SOURCE_DIR}/sim_hil/scenarios/vft/simple/testo01.txt 0 sim-first 21100 ${CMAKE_CURRENT_BINARY_DIR}/hil-simple)
add_test(NAME hil_udp_hard_scene
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil/two_processes.sh $<TARGET_FILE:foresight> ${PROJECT_SOURCE_DIR}/config/sim.yaml
                 ${PROJECT_SOURCE_DIR}/sim_hil/scenarios/vft/hard/test10.txt 0 controller-first 21102 ${CMAKE_CURRENT_BINARY_DIR}/hil-hard)
set_tests_properties(hil_udp_simple_scene hil_udp_hard_scene PROPERTIES LABELS hil TIMEOUT 600)
# The HIL simulator's configuration, links and the lockstep clock segment (a simulator thread).
foresight_add_test(NAME bench_hil_simulator_test SOURCES bench/hil_simulator_test.cpp LIBS foresight::bench LABELS threaded)
# bench soak: two short episodes through the controller (a simulator thread, UDP on loopback).
foresight_add_test(NAME bench_soak_test SOURCES bench/soak_test.cpp LIBS foresight::bench LABELS threaded)
add_test(NAME hil_controller_killed
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil/controller_killed.sh $<TARGET_FILE:foresight> ${PROJECT_SOURCE_DIR}/config/sim.yaml
                 ${PROJECT_SOURCE_DIR}/sim_hil/scenarios/vft/hard/test10.txt 21104 ${CMAKE_CURRENT_BINARY_DIR}/hil-killed)
set_tests_properties(hil_controller_killed PROPERTIES LABELS hil TIMEOUT 300)
add_test(NAME hil_fault_matrix
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil/fault_matrix.sh $<TARGET_FILE:foresight> 21200 ${CMAKE_CURRENT_BINARY_DIR}/hil-faults)
# COST: started first, beside kernel_boot (the two longest tests; see tests/kernel/CMakeLists.txt).
set_tests_properties(hil_fault_matrix PROPERTIES LABELS hil TIMEOUT 1200 COST 500)
# foresight run as a Type=notify service: READY, the watchdog, the hold for the operator's go.
add_test(NAME hil_service_notify
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/hil/service_notify.py $<TARGET_FILE:foresight> ${PROJECT_SOURCE_DIR}/config/sim.yaml
                 ${PROJECT_SOURCE_DIR}/config/robot.yaml ${PROJECT_SOURCE_DIR}/sim_hil/scenarios/vft/simple/testo01.txt 21300
                 ${CMAKE_CURRENT_BINARY_DIR}/hil-service)
set_tests_properties(hil_service_notify PROPERTIES LABELS hil TIMEOUT 300)
# Fuzz inputs as regression tests: every committed seed (tests/fuzz/corpus/<target>/) and crash
# input (tests/fuzz/regressions/<target>/) replayed through its target's body, with gcc and
# without libFuzzer (the libFuzzer build is the fuzz preset, scripts/fuzz).
include(${CMAKE_CURRENT_SOURCE_DIR}/fuzz/targets.cmake)
foresight_add_test(NAME fuzz_corpus_test SOURCES fuzz/fuzz_corpus_test.cpp ${FORESIGHT_FUZZ_BODY_SOURCES}
                   LIBS ${FORESIGHT_FUZZ_ALL_LIBS})
target_compile_definitions(fuzz_corpus_test PRIVATE FORESIGHT_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz"
                           ${FORESIGHT_FUZZ_DEFINITIONS})
