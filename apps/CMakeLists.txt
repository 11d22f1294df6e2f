add_executable(foresight
  main.cpp
  cli_util.cpp
  cmd_bench.cpp
  cmd_bench_can.cpp
  cmd_demo.cpp
  cmd_sim.cpp
  snapshot.cpp)
target_link_libraries(foresight PRIVATE
  foresight::bench foresight::sim_hil foresight::models
  CLI11::CLI11 nlohmann_json::nlohmann_json opencv_imgcodecs foresight::compile_options)
target_link_libraries(foresight PRIVATE foresight::drivers)
