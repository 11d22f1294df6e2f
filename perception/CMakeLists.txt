add_library(foresight_perception
  src/foreground.cpp
  src/heightmap.cpp
  src/instance_fit.cpp
  src/overlay.cpp
  src/pipeline.cpp
  src/point_cloud.cpp
  src/rgbd_input.cpp
  src/segmentation.cpp
  src/target.cpp
  src/tracking.cpp)
add_library(foresight::perception ALIAS foresight_perception)
target_include_directories(foresight_perception PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(foresight_perception
  PUBLIC foresight::models Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc foresight::compile_options)
