# A project outside Foresight that uses it through find_package (tests/install/consumer.sh).
cmake_minimum_required(VERSION 3.25)
project(foresight_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(foresight 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE foresight::anytime_mcts foresight::models foresight::rt)
