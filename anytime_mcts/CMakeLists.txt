add_library(foresight_anytime_mcts
  src/candidates.cpp
  src/planner.cpp
  src/planner_factory.cpp
  src/thread_pool.cpp)
add_library(foresight::anytime_mcts ALIAS foresight_anytime_mcts)
# Compiled on its own in a unity build: its tree's nodes are types of its anonymous namespace,
# which GCC warns about (-Wsubobject-linkage) in a file included from another.
set_source_files_properties(src/planner.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(foresight_anytime_mcts PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foresight_anytime_mcts PUBLIC foresight::models Threads::Threads PRIVATE $<BUILD_INTERFACE:foresight::compile_options>)
