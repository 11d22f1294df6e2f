# The fuzz targets (tests/fuzz/fuzz_targets.hpp lists the same names and bodies): for each, the
# body function and the libraries it feeds. Included by tests/fuzz/CMakeLists.txt (libFuzzer
# executables) and by tests/CMakeLists.txt (fuzz_corpus_test, the normal build).
set(FORESIGHT_FUZZ_TARGETS
  fuzz_scene fuzz_drives_yaml fuzz_push_params_yaml fuzz_robot_yaml fuzz_sim_yaml
  fuzz_canopen_master fuzz_cannelloni fuzz_mcap_reader fuzz_perception_frame)

set(FORESIGHT_FUZZ_BODY_fuzz_scene FuzzScene)
set(FORESIGHT_FUZZ_BODY_fuzz_drives_yaml FuzzDrivesYaml)
set(FORESIGHT_FUZZ_BODY_fuzz_push_params_yaml FuzzPushParamsYaml)
set(FORESIGHT_FUZZ_BODY_fuzz_robot_yaml FuzzRobotYaml)
set(FORESIGHT_FUZZ_BODY_fuzz_sim_yaml FuzzSimYaml)
set(FORESIGHT_FUZZ_BODY_fuzz_canopen_master FuzzCanopenMaster)
set(FORESIGHT_FUZZ_BODY_fuzz_cannelloni FuzzCannelloni)
set(FORESIGHT_FUZZ_BODY_fuzz_mcap_reader FuzzMcapReader)
set(FORESIGHT_FUZZ_BODY_fuzz_perception_frame FuzzPerceptionFrame)

set(FORESIGHT_FUZZ_LIBS_fuzz_scene foresight::sim_hil)
set(FORESIGHT_FUZZ_LIBS_fuzz_drives_yaml foresight::drivers)
set(FORESIGHT_FUZZ_LIBS_fuzz_push_params_yaml foresight::models)
set(FORESIGHT_FUZZ_LIBS_fuzz_robot_yaml foresight::rt yaml-cpp)
set(FORESIGHT_FUZZ_LIBS_fuzz_sim_yaml foresight::bench)
set(FORESIGHT_FUZZ_LIBS_fuzz_canopen_master foresight::drivers foresight::sim_hil)
set(FORESIGHT_FUZZ_LIBS_fuzz_cannelloni foresight::drivers)
set(FORESIGHT_FUZZ_LIBS_fuzz_mcap_reader foresight::rt nlohmann_json::nlohmann_json)
set(FORESIGHT_FUZZ_LIBS_fuzz_perception_frame foresight::perception foresight::sim_hil opencv_core opencv_imgproc)

# Every body's source with the shared helpers, and the union of their libraries (fuzz_corpus_test
# builds and links them all).
set(FORESIGHT_FUZZ_BODY_SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_support.cpp)
set(FORESIGHT_FUZZ_ALL_LIBS "")
foreach(_fuzz ${FORESIGHT_FUZZ_TARGETS})
  list(APPEND FORESIGHT_FUZZ_BODY_SOURCES ${CMAKE_CURRENT_LIST_DIR}/${_fuzz}.cpp)
  list(APPEND FORESIGHT_FUZZ_ALL_LIBS ${FORESIGHT_FUZZ_LIBS_${_fuzz}})
endforeach()
list(REMOVE_DUPLICATES FORESIGHT_FUZZ_ALL_LIBS)
# Compiled into fuzz_support.cpp: the config/ folder whose files the bodies copy or load.
set(FORESIGHT_FUZZ_DEFINITIONS FORESIGHT_FUZZ_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
