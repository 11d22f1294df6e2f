# CAN transports, CANopen master, CiA 402 drives, UR5e kinematics and motion (ARCHITECTURE.md).
add_library(foresight_drivers
  src/bus_load.cpp
  src/can_frame.cpp
  src/can_transport.cpp
  src/cannelloni.cpp
  src/canopen_codec.cpp
  src/canopen_master.cpp
  src/counted_transport.cpp
  src/cia402.cpp
  src/device_config.cpp
  src/fault_transport.cpp
  src/gripper_drive.cpp
  src/motion.cpp
  src/robot_hardware.cpp
  src/sdo_client.cpp
  src/socketcan_transport.cpp
  src/udp_can_transport.cpp
  src/ur5e_kinematics.cpp
  src/virtual_can_bus.cpp)
add_library(foresight::drivers ALIAS foresight_drivers)
target_include_directories(foresight_drivers PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foresight_drivers PUBLIC Eigen3::Eigen PRIVATE yaml-cpp $<BUILD_INTERFACE:foresight::compile_options>)
