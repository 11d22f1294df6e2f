# Real-kernel SocketCAN test (docs/drivers.md, testing SocketCAN): the host kernel has no CAN, so
# these binaries run inside Debian's kernel booted under QEMU by run_kernel_tests.sh. Label: kernel.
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
add_test(NAME kernel_boot
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_kernel_tests.sh boot ${_work}
                 $<TARGET_FILE:drivers_socketcan_transport_test> $<TARGET_FILE:foresight_can_probe>
                 ${PROJECT_SOURCE_DIR}/config/drives.yaml ${_work}/export.log)
set_tests_properties(kernel_boot PROPERTIES LABELS kernel FIXTURES_SETUP kernel_run FIXTURES_REQUIRED kernel_export
                     TIMEOUT 600 RUN_SERIAL TRUE)
foreach(_name socketcan_backend canopen_two_process can_utils_see_our_frame our_receiver_sees_cansend
              master_ignores_unknown_and_bad_length canplayer_plays_our_export)
  add_test(NAME kernel_${_name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_kernel_tests.sh check ${_work} ${_name})
  set_tests_properties(kernel_${_name} PROPERTIES LABELS kernel FIXTURES_REQUIRED kernel_run)
endforeach()
