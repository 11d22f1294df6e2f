add_library(foresight_models
  src/data_files.cpp
  src/geometry.cpp
  src/grasp_evaluator.cpp
  src/optimize.cpp
  src/push_model.cpp
  src/push_params.cpp
  src/shapes.cpp
  src/world_state.cpp)
add_library(foresight::models ALIAS foresight_models)
target_include_directories(foresight_models PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foresight_models PUBLIC Eigen3::Eigen PRIVATE yaml-cpp $<BUILD_INTERFACE:foresight::compile_options>)
# The build-tree fallback of the data search path (data_files.hpp).
target_compile_definitions(foresight_models PRIVATE FORESIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
