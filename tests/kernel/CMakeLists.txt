# Real-kernel SocketCAN test (docs/drivers.md, testing SocketCAN): the host kernel has no CAN, so
# these binaries run inside Debian's kernel booted under QEMU by run_kernel_tests.sh. Label: kernel.
add_executable(drivers_socketcan_transport_test ../drivers/socketcan_transport_test.cpp)
target_link_libraries(drivers_socketcan_transport_test PRIVATE foresight::drivers GTest::gtest GTest::gtest_main
                      foresight::compile_options)
add_executable(foresight_can_probe can_probe.cpp)
target_link_libraries(foresight_can_probe PRIVATE foresight::drivers foresight::sim_hil foresight::compile_options)

set(_work ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME kernel_boot
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_kernel_tests.sh boot ${_work}
                 $<TARGET_FILE:drivers_socketcan_transport_test> $<TARGET_FILE:foresight_can_probe>
                 ${PROJECT_SOURCE_DIR}/config/drives.yaml)
set_tests_properties(kernel_boot PROPERTIES LABELS kernel FIXTURES_SETUP kernel_run TIMEOUT 600 RUN_SERIAL TRUE)
foreach(_name socketcan_backend canopen_two_process can_utils_see_our_frame our_receiver_sees_cansend
              master_ignores_unknown_and_bad_length)
  add_test(NAME kernel_${_name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_kernel_tests.sh check ${_work} ${_name})
  set_tests_properties(kernel_${_name} PROPERTIES LABELS kernel FIXTURES_REQUIRED kernel_run)
endforeach()
