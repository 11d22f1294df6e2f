# The libraries Foresight's own libraries link (Debian packages). Included by the build and by the
# installed foresightConfig.cmake, so a consumer of find_package(foresight) finds the same ones.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fcl REQUIRED)
# zlib: only its crc32, for the MCAP chunk and section checksums (rt/mcap.hpp).
find_package(ZLIB REQUIRED)

# OpenCV: Debian's libopencv-dev ships the CMake config but drags in ~150 packages (Qt, VTK,
# MPI); we need only core, imgproc and imgcodecs, whose -dev packages have no config. Use the
# upstream config when present, else FindOpenCVModules.cmake over the three -dev packages.
find_package(OpenCV 4 QUIET CONFIG COMPONENTS core imgproc imgcodecs)
if(NOT OpenCV_FOUND)
  find_package(OpenCVModules REQUIRED COMPONENTS core imgproc imgcodecs)
endif()

# Bullet in double precision (as PyBullet, which produced the published scenes). Debian ships
# the float64 build with a variable-only config; wrap it in an imported target.
find_package(Bullet REQUIRED CONFIG CONFIGS BulletConfig-float64.cmake)
if(NOT TARGET foresight::bullet)
  add_library(foresight_bullet INTERFACE IMPORTED)
  set(_bullet_libs "")
  foreach(_lib BulletDynamics-float64 BulletCollision-float64 LinearMath-float64)
    find_library(_path_${_lib} NAMES ${_lib} HINTS ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS} REQUIRED)
    list(APPEND _bullet_libs ${_path_${_lib}})
  endforeach()
  set_target_properties(foresight_bullet PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR}"
    INTERFACE_COMPILE_DEFINITIONS "BT_USE_DOUBLE_PRECISION"
    INTERFACE_LINK_LIBRARIES "${_bullet_libs}")
  add_library(foresight::bullet ALIAS foresight_bullet)
endif()
