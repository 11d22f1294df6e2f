# Finds OpenCV 4 modules from Debian's per-module -dev packages (libopencv-<module>-dev), which
# ship headers and libraries but no CMake config. Defines the imported targets opencv_<module>
# that OpenCV's own config would define.
find_path(OpenCVModules_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
set(_missing "")
foreach(_module IN LISTS OpenCVModules_FIND_COMPONENTS)
  find_library(OpenCVModules_${_module}_LIBRARY opencv_${_module})
  if(OpenCVModules_${_module}_LIBRARY AND OpenCVModules_INCLUDE_DIR)
    if(NOT TARGET opencv_${_module})
      add_library(opencv_${_module} UNKNOWN IMPORTED)
      set_target_properties(opencv_${_module} PROPERTIES
        IMPORTED_LOCATION "${OpenCVModules_${_module}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${OpenCVModules_INCLUDE_DIR}")
    endif()
    set(OpenCVModules_${_module}_FOUND TRUE)
  else()
    list(APPEND _missing ${_module})
  endif()
endforeach()
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(OpenCVModules
  REQUIRED_VARS OpenCVModules_INCLUDE_DIR HANDLE_COMPONENTS
  REASON_FAILURE_MESSAGE "missing OpenCV modules: ${_missing} (run scripts/install-deps)")
