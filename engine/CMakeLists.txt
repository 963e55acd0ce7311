# grancyl_analysis: observables only (no physics state); the client links just this.
add_library(grancyl_analysis
  src/observables.cpp)
add_library(grancyl::analysis ALIAS grancyl_analysis)
target_include_directories(grancyl_analysis PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The public headers use C++20 (<span>, designated initialisers): a consumer needs it too.
target_compile_features(grancyl_analysis PUBLIC cxx_std_20)

# grancyl_engine: the model and its integrator.
add_library(grancyl_engine
  src/scene.cpp
  src/fill.cpp
  src/scene_warnings.cpp
  src/particles.cpp
  src/initial_state.cpp
  src/neighbour_list.cpp
  src/pair_kernel_select.cpp
  src/pair_kernel_generic.cpp
  src/pair_kernel_avx2.cpp
  src/pair_kernel_avx512.cpp
  src/candidate_scan_avx512.cpp
  src/simulation.cpp
  src/simulation_setup.cpp
  src/simulation_lists.cpp
  src/simulation_step.cpp
  src/boundary_forces.cpp
  src/simulation_checks.cpp
  src/simulation_measures.cpp)
add_library(grancyl::engine ALIAS grancyl_engine)
target_include_directories(grancyl_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(grancyl_engine PUBLIC grancyl_analysis PRIVATE OpenMP::OpenMP_CXX)
# The pair kernel is built for three instruction sets and chosen at run time (the candidate
# test of the list build for two). No FMA contraction anywhere in them, so every variant
# gives the same bits.
set_source_files_properties(src/pair_kernel_generic.cpp src/pair_kernel_avx2.cpp
  src/pair_kernel_avx512.cpp src/neighbour_list.cpp src/candidate_scan_avx512.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-fno-trapping-math")
set_property(SOURCE src/pair_kernel_avx2.cpp APPEND PROPERTY COMPILE_OPTIONS -mavx2)
set_property(SOURCE src/pair_kernel_avx512.cpp src/candidate_scan_avx512.cpp APPEND PROPERTY COMPILE_OPTIONS
  -mavx512f -mavx512dq -mavx512vl -mprefer-vector-width=512)

set_target_properties(grancyl_analysis PROPERTIES EXPORT_NAME analysis)
set_target_properties(grancyl_engine PROPERTIES EXPORT_NAME engine)
set(GRANCYL_ENGINE_TARGETS grancyl_analysis grancyl_engine)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/scene_file.cpp)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
  add_library(grancyl_scene_file src/scene_file.cpp src/scene_text.cpp src/scene_validation.cpp
    src/scene_writer.cpp)
  add_library(grancyl::scene_file ALIAS grancyl_scene_file)
  set_target_properties(grancyl_scene_file PROPERTIES EXPORT_NAME scene_file)
  target_link_libraries(grancyl_scene_file PUBLIC grancyl_engine PRIVATE PkgConfig::TOMLPP)
  list(APPEND GRANCYL_ENGINE_TARGETS grancyl_scene_file)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/io/CMakeLists.txt)
  add_subdirectory(io)
  add_subdirectory(run)
endif()

install(TARGETS ${GRANCYL_ENGINE_TARGETS} EXPORT grancylTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/grancyl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
