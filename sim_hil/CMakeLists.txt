add_library(foresight_sim_hil
  src/block_meshes.cpp
  src/ground_truth.cpp
  src/reference_world.cpp
  src/rgbd_camera.cpp
  src/scenario.cpp
  src/scene_overlap.cpp
  src/dense_generator.cpp
  src/scene_generator.cpp
  src/scene_view.cpp
  src/suites.cpp)
add_library(foresight::sim_hil ALIAS foresight_sim_hil)
target_include_directories(foresight_sim_hil PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foresight_sim_hil
  PUBLIC foresight::models Eigen3::Eigen opencv_core
  PRIVATE foresight::bullet opencv_imgproc opencv_imgcodecs $<BUILD_INTERFACE:foresight::compile_options>)
# CANopen drive emulators (the drivers' simulated twins); foresight::drivers for codecs only.
target_sources(foresight_sim_hil PRIVATE src/drive_emulator.cpp)
target_link_libraries(foresight_sim_hil PUBLIC foresight::drivers)
