# grancyld: the gRPC run-control daemon. grancyld_core holds everything but main() so the
# tests can link the domain parts directly.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(spdlog REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(gRPC CONFIG QUIET)
if(gRPC_FOUND)
  set(GRANCYL_GRPC_REFLECTION gRPC::grpc++_reflection)
else()
  find_library(GRANCYL_GRPC_REFLECTION grpc++_reflection REQUIRED)
endif()

add_library(grancyld_core STATIC
  artifacts.cpp
  auth.cpp
  config.cpp
  frame_filter.cpp
  frame_parts.cpp
  grpc_service.cpp
  ids.cpp
  proto_convert.cpp
  run_manager.cpp
  run_outputs.cpp
  run_queries.cpp
  run_recovery.cpp
  run_worker.cpp
  run_registry.cpp
  run_state.cpp
  scene_convert.cpp)
if(GRANCYL_OWN_REFLECTION_V1)
  target_sources(grancyld_core PRIVATE reflection_v1.cpp)
endif()
target_include_directories(grancyld_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(grancyld_core PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(grancyld_core
  PUBLIC grancyl_proto grancyl_engine grancyl_scene_file spdlog::spdlog Threads::Threads
  PRIVATE PkgConfig::SQLITE3 PkgConfig::TOMLPP OpenSSL::Crypto)
# RunDriver and the HDF5 writers it uses live in libraries of their own once they exist.
foreach(lib grancyl_run grancyl_io)
  if(TARGET ${lib})
    target_link_libraries(grancyld_core PUBLIC ${lib})
  endif()
endforeach()

add_executable(grancyld main.cpp)
target_compile_options(grancyld PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(grancyld PRIVATE grancyld_core ${GRANCYL_GRPC_REFLECTION})

install(TARGETS grancyld RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
