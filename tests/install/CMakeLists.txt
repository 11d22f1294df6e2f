# The installed tree and the Debian packages, built from this build tree (docs/install.md).
if(CMAKE_CROSSCOMPILING)  # cross builds (scripts/cross-arm64): the scripts run the installed arm64 program and the host's dpkg
  return()
endif()
add_test(NAME install_consumer
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/consumer-work)
add_test(NAME install_debian_package
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/package-work)
set_tests_properties(install_consumer install_debian_package PROPERTIES LABELS install TIMEOUT 600)
