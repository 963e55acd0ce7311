# grancyl-client: command-line client for grancyld. Its figures come from grancyl_plot (plot/).
if(NOT TARGET grancyl_proto)
  message(STATUS "grancyl-client: no grancyl_proto target, skipping client/")
  return()
endif()

find_package(CLI11 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GRANCYL_CLIENT_TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# Everything but main(), so that tests can use the pieces.
add_library(grancyl_client_core STATIC
  src/status_mapping.cpp
  src/connection.cpp
  src/run_format.cpp
  src/progress.cpp
  src/interrupt.cpp
  src/sample_follow.cpp
  src/run_commands.cpp
  src/events_command.cpp
  src/health_command.cpp
  src/json_text.cpp
  src/fetch_plan.cpp
  src/fetch_command.cpp
  src/scene_geometry.cpp
  src/frame_decode.cpp
  src/plot_data.cpp
  src/plot_command.cpp
  src/snapshot_request.cpp)
target_include_directories(grancyl_client_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(grancyl_client_core
  PUBLIC grancyl_proto grancyl_analysis grancyl_plot Threads::Threads
  PRIVATE PkgConfig::GRANCYL_CLIENT_TOMLPP)

# Snapshots (H5MD) and `plot --file` need the file formats (grancyl_formats, HDF5); without
# them those commands say so. The client links no engine code: the formats, the analysis
# (observables) and the proto are all it needs.
if(TARGET grancyl_formats)
  target_sources(grancyl_client_core PRIVATE src/snapshot_command.cpp src/plot_file_source.cpp)
  target_link_libraries(grancyl_client_core PRIVATE grancyl_formats)
else()
  target_sources(grancyl_client_core PRIVATE src/snapshot_command_unavailable.cpp
                                             src/plot_file_source_unavailable.cpp)
endif()

add_executable(grancyl-client src/main.cpp)
target_link_libraries(grancyl-client PRIVATE grancyl_client_core CLI11::CLI11)
if(TARGET grancyl_render)
  target_link_libraries(grancyl-client PRIVATE grancyl_render)
  target_compile_definitions(grancyl-client PRIVATE GRANCYL_HAVE_RENDER)
endif()
install(TARGETS grancyl-client RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
