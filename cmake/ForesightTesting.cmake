# foresight_add_test(NAME name SOURCES a.cpp... LIBS lib... [LABELS label...])
# Builds one GoogleTest executable and registers its tests with ctest.
include(GoogleTest)
function(foresight_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} foresight::test_support GTest::gtest GTest::gtest_main
                        foresight::compile_options)
  set(_labels unit ${T_LABELS})
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${_labels}"
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()
