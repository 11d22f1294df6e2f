add_executable(foresight
  main.cpp
  cli_util.cpp
  plan_picture.cpp
  latency_plot.cpp
  cmd_bench.cpp
  cmd_bench_can.cpp
  cmd_bench_model.cpp
  cmd_bench_retrieval.cpp
  cmd_bench_perception.cpp
  cmd_bench_rt.cpp
  cmd_bench_hil.cpp
  cmd_bench_soak.cpp
  cmd_calibrate.cpp
  cmd_calibrate_camera.cpp
  cmd_camera_bridge.cpp
  cmd_demo.cpp
  cmd_plan.cpp
  cmd_log.cpp
  cmd_perceive.cpp
  cmd_profile.cpp
  cmd_replay.cpp
  cmd_run.cpp
  run_setup.cpp
  cmd_sim.cpp
  cmd_sim_hil.cpp
  snapshot.cpp
  trace_picture.cpp)
target_link_libraries(foresight PRIVATE
  foresight::anytime_mcts foresight::bench foresight::sim_hil foresight::models
  CLI11::CLI11 nlohmann_json::nlohmann_json opencv_imgcodecs foresight::compile_options)
target_compile_definitions(foresight PRIVATE FORESIGHT_VERSION="${PROJECT_VERSION}")
target_link_libraries(foresight PRIVATE foresight::drivers foresight::rt)
target_link_libraries(foresight PRIVATE foresight::perception opencv_imgproc)
