# foresight_add_test(NAME name SOURCES a.cpp... LIBS lib... [LABELS label]): label "unit" unless given (e.g. "threaded")
# Builds one GoogleTest executable and registers its tests with ctest.
include(GoogleTest)
function(foresight_add_test)
  cmake_parse_arguments(T "ONE_PROCESS" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} foresight::test_support GTest::gtest GTest::gtest_main
                        foresight::compile_options)
  target_precompile_headers(${T_NAME} REUSE_FROM foresight_test_pch)  # tests/CMakeLists.txt
  # One label a test: gtest_discover_tests splits a list value into separate property arguments
  # (LABELS "unit;threaded" became LABELS unit, and "threaded" matched nothing).
  list(LENGTH T_LABELS _count)
  if(_count GREATER 1)
    message(FATAL_ERROR "foresight_add_test(${T_NAME}): one label at most, got ${T_LABELS}")
  endif()
  set(_label unit)
  if(_count EQUAL 1)
    set(_label ${T_LABELS})
  endif()
  # LABEL_tests builds every test of a label (the tsan preset builds only threaded_tests).
  if(NOT TARGET ${_label}_tests)
    add_custom_target(${_label}_tests)
  endif()
  add_dependencies(${_label}_tests ${T_NAME})
  # ONE_PROCESS: the whole binary is one ctest test, for suites whose tests share one costly
  # setup (a recorded episode) that a process per test would repeat.
  if(T_ONE_PROCESS)
    add_test(NAME ${T_NAME} COMMAND ${T_NAME} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(${T_NAME} PROPERTIES LABELS ${_label})
  else()
    gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${_label}
                         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
endfunction()
