# Install rules (FHS), the CMake package config (find_package(foresight)) and the Debian packages
# (CPack): "foresight" (program, data, docs, service) and "foresight-dev" (headers, static
# libraries, package config). docs/install.md.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(FORESIGHT_DATA_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/foresight)
set(FORESIGHT_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/foresight)

# The program and the data it finds through <prefix>/share/foresight (models/data_files.hpp).
install(TARGETS foresight RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(DIRECTORY config/ DESTINATION ${FORESIGHT_DATA_INSTALL_DIR}/config COMPONENT runtime PATTERN service EXCLUDE)
# The service (docs/install.md): its unit, its user, and the CAN bring-up as an example.
install(FILES config/service/foresight.service DESTINATION lib/systemd/system COMPONENT runtime)
install(FILES config/service/foresight.sysusers DESTINATION lib/sysusers.d RENAME foresight.conf
        COMPONENT runtime)
install(FILES config/service/80-foresight-can0.network DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples COMPONENT runtime)
install(DIRECTORY sim_hil/scenarios/ DESTINATION ${FORESIGHT_DATA_INSTALL_DIR}/scenarios COMPONENT runtime)
install(FILES README.md ARCHITECTURE.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)

# The libraries, their headers and the exported targets foresight::models, foresight::rt, ...
set(_foresight_libraries models drivers perception sim_hil anytime_mcts mcap rt bench)
foreach(_lib IN LISTS _foresight_libraries)
  set_target_properties(foresight_${_lib} PROPERTIES EXPORT_NAME ${_lib})
endforeach()
list(TRANSFORM _foresight_libraries PREPEND foresight_ OUTPUT_VARIABLE _foresight_targets)
install(TARGETS ${_foresight_targets} EXPORT foresightTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(_dir models drivers perception sim_hil anytime_mcts rt bench)
  install(DIRECTORY ${_dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
endforeach()
install(EXPORT foresightTargets NAMESPACE foresight:: DESTINATION ${FORESIGHT_CMAKE_INSTALL_DIR} COMPONENT dev)
configure_package_config_file(cmake/foresightConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/foresightConfig.cmake
                              INSTALL_DESTINATION ${FORESIGHT_CMAKE_INSTALL_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/foresightConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/foresightConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/foresightConfigVersion.cmake
              cmake/foresightLinkDependencies.cmake cmake/FindOpenCVModules.cmake
        DESTINATION ${FORESIGHT_CMAKE_INSTALL_DIR} COMPONENT dev)

# Debian packages: the runtime's dependencies from dpkg-shlibdeps (the shared libraries the
# program links), the -dev package's from the -dev packages the headers and targets need.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME foresight)
set(CPACK_PACKAGE_VENDOR "Foresight")
set(CPACK_PACKAGE_CONTACT "Foresight maintainers <foresight@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Real-time controller that retrieves a target object from packed clutter")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME foresight)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "can-utils")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/config/service/debian/postinst ${CMAKE_CURRENT_SOURCE_DIR}/config/service/debian/prerm)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME foresight-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "libeigen3-dev, libyaml-cpp-dev, nlohmann-json3-dev, libfcl-dev, zlib1g-dev, libopencv-core-dev, libopencv-imgproc-dev, libopencv-imgcodecs-dev, libbullet-dev, libreaderwriterqueue-dev")
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION "The foresight program, its default configurations, the published scenes and the documentation")
set(CPACK_COMPONENT_DEV_DESCRIPTION "Headers, static libraries and the CMake package config (find_package(foresight))")
include(CPack)
