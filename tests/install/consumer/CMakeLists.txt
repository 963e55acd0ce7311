# A downstream project: find the installed grancyl package and run a few steps.
cmake_minimum_required(VERSION 3.25)
project(grancyl_consumer LANGUAGES C CXX)
# No CMAKE_CXX_STANDARD: the package's targets must ask for C++20 themselves.
find_package(grancyl REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE grancyl::engine grancyl::run)
# The file formats alone, as a reader of a run's files would use them (no engine).
add_executable(formats_consumer formats_consumer.cpp)
target_link_libraries(formats_consumer PRIVATE grancyl::formats)
