# grancyl_render: pictures of the drum (docs/render.md). A z-buffered sphere renderer of its
# own drawing into grancyl_plot's canvas (PNG files and text come from there), H5MD frame series, and the `render` command line (grancyl-render, and
# grancyl-client render through add_render_subcommand).
#
# Inside the grancyl build this is add_subdirectory(render). It also configures on its own,
# pulling in the engine from ../engine:  cmake -S render -B build-render
cmake_minimum_required(VERSION 3.25)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(grancyl VERSION 0.1.0 LANGUAGES C CXX)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  include(GNUInstallDirs)
  include(CTest)
  add_compile_options(-Wall -Wextra)
  find_package(OpenMP REQUIRED COMPONENTS CXX)
  find_package(Threads REQUIRED)
  set(GRANCYL_RENDER_STANDALONE ON)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../engine ${CMAKE_BINARY_DIR}/engine)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../plot ${CMAKE_BINARY_DIR}/plot)
endif()

if(NOT TARGET grancyl_formats)
  message(STATUS "grancyl_render: no grancyl_formats target (engine/io), skipping render/")
  return()
endif()

find_package(CLI11 CONFIG REQUIRED)
find_package(OpenMP COMPONENTS CXX)

add_library(grancyl_render
  src/renderer.cpp
  src/series.cpp
  src/cli.cpp)
add_library(grancyl::render ALIAS grancyl_render)
target_include_directories(grancyl_render PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(grancyl_render
  PUBLIC grancyl_analysis grancyl_formats grancyl_plot
  PRIVATE CLI11::CLI11)
if(OpenMP_CXX_FOUND)
  target_link_libraries(grancyl_render PRIVATE OpenMP::OpenMP_CXX)
endif()
target_compile_features(grancyl_render PUBLIC cxx_std_20)

add_executable(grancyl-render src/main.cpp)
target_link_libraries(grancyl-render PRIVATE grancyl_render)
install(TARGETS grancyl-render RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Timing of a 72,000-grain frame in every view (not a test; run it by hand).
add_executable(bench_render src/bench_render.cpp)
target_link_libraries(bench_render PRIVATE grancyl_render)

if(GRANCYL_RENDER_STANDALONE AND BUILD_TESTING
   AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/../tests/render/CMakeLists.txt)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../tests/render ${CMAKE_BINARY_DIR}/tests/render)
endif()
