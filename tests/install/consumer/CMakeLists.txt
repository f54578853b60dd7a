# A tiny program built against an installed fpc: find_package(fpc) must give fpc::core.
cmake_minimum_required(VERSION 3.25)
project(fpc_consumer LANGUAGES CXX)
find_package(fpc 0.1 CONFIG REQUIRED)
add_executable(fpc_consumer main.cpp)
target_link_libraries(fpc_consumer PRIVATE fpc::core)
