# Real-kernel SocketCAN test (docs/drivers.md, testing SocketCAN): the host kernel has no CAN, so
# these binaries run inside Debian's kernel booted under QEMU by run_kernel_tests.sh. Label: kernel.
if(CMAKE_CROSSCOMPILING)  # cross builds (scripts/cross-arm64): an x86-64 guest kernel cannot run arm64 binaries
  return()
endif()
add_executable(drivers_socketcan_transport_test ../drivers/socketcan_transport_test.cpp)
target_link_libraries(drivers_socketcan_transport_test PRIVATE foresight::drivers GTest::gtest GTest::gtest_main
                      foresight::compile_options)
add_executable(foresight_can_probe can_probe.cpp)
target_link_libraries(foresight_can_probe PRIVATE foresight::drivers foresight::sim_hil foresight::compile_options)

set(_work ${CMAKE_CURRENT_BINARY_DIR})
# A recorded run's first 600 CAN frames, exported for canplayer (the controller's real traffic).
add_test(NAME kernel_candump_export
         COMMAND sh -c "\"$1\" run --sim --scenario \"$2\" --ground-truth --iterations 40 --threads 1 --record \"$3/run.mcap\" > \"$3/run.log\" && \"$1\" log export --candump \"$3/run.mcap\" --out \"$3/export-all.log\" && head -n 600 \"$3/export-all.log\" > \"$3/export.log\""
                 sh $<TARGET_FILE:foresight> ${PROJECT_SOURCE_DIR}/sim_hil/scenarios/vft/simple/testo01.txt ${_work})
set_tests_properties(kernel_candump_export PROPERTIES LABELS kernel FIXTURES_SETUP kernel_export TIMEOUT 300)
# One boot runs everything, the HIL run over vcan0 included (foresight from the host's filesystem).
set(_hil_scene ${PROJECT_SOURCE_DIR}/sim_hil/scenarios/vft/simple/testo01.txt)
add_test(NAME kernel_boot
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_kernel_tests.sh boot ${_work}
                 $<TARGET_FILE:drivers_socketcan_transport_test> $<TARGET_FILE:foresight_can_probe>
                 ${PROJECT_SOURCE_DIR}/config/drives.yaml ${_work}/export.log
                 $<TARGET_FILE:foresight> ${CMAKE_CURRENT_SOURCE_DIR}/sim_tcg.yaml ${_hil_scene})
# The longest test with hil_fault_matrix: COST starts it first (a fresh clone has no timings), so
# that the shorter tests fill the other job around it; the guest's one CPU is one host thread.
set_tests_properties(kernel_boot PROPERTIES LABELS kernel FIXTURES_SETUP kernel_run FIXTURES_REQUIRED kernel_export
                     TIMEOUT 600 COST 400)
foreach(_name socketcan_backend canopen_two_process can_utils_see_our_frame our_receiver_sees_cansend
              master_ignores_unknown_and_bad_length canplayer_plays_our_export)
  add_test(NAME kernel_${_name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_kernel_tests.sh check ${_work} ${_name})
  set_tests_properties(kernel_${_name} PROPERTIES LABELS kernel FIXTURES_REQUIRED kernel_run)
endforeach()
# Hardware in the loop over vcan0 inside the emulated kernel (docs/hil.md): the run's outcome, the
# recorded drive side played back by canplayer, the in-process twin, Wireshark's CANopen judge.
add_test(NAME kernel_hil_vcan COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil_checks.sh result ${_work})
add_test(NAME kernel_hil_vcan_canplayer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_kernel_tests.sh check ${_work} hil_vcan_canplayer)
add_test(NAME kernel_hil_vcan_twin
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil_checks.sh twin ${_work} $<TARGET_FILE:foresight>
                 ${CMAKE_CURRENT_SOURCE_DIR}/sim_tcg.yaml ${_hil_scene})
add_test(NAME kernel_hil_vcan_wireshark COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil_checks.sh wireshark ${_work})
set_tests_properties(kernel_hil_vcan kernel_hil_vcan_canplayer kernel_hil_vcan_twin kernel_hil_vcan_wireshark
                     PROPERTIES LABELS "kernel;hil" FIXTURES_REQUIRED kernel_run)
set_tests_properties(kernel_hil_vcan_wireshark PROPERTIES SKIP_RETURN_CODE 77)
