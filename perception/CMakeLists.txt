add_library(foresight_perception
  src/camera_source.cpp
  src/composite.cpp
  src/foreground.cpp
  src/heightmap.cpp
  src/instance_fit.cpp
  src/overlay.cpp
  src/pipeline.cpp
  src/point_cloud.cpp
  src/table_plane.cpp
  src/camera_calibration.cpp
  src/rgbd_input.cpp
  src/segmentation.cpp
  src/shm_camera.cpp
  src/target.cpp
  src/tracking.cpp)
add_library(foresight::perception ALIAS foresight_perception)
target_include_directories(foresight_perception PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foresight_perception
  PUBLIC foresight::models Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json rt $<BUILD_INTERFACE:foresight::compile_options>)
