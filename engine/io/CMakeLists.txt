# grancyl_io: checkpoints, H5MD snapshots and time series in HDF5 (docs/checkpoint.md,
# docs/h5md.md, docs/timeseries.md).
find_package(HDF5 REQUIRED COMPONENTS C)

# grancyl_formats: the files a run leaves that others read (H5MD snapshots, the time series),
# written and read without the engine: the client and the renderer link this, not the engine.
add_library(grancyl_formats
  src/errors.cpp
  src/h5_file.cpp
  src/durable_write.cpp
  src/build_info.cpp
  src/selection.cpp
  src/xdmf.cpp
  src/h5md_writer.cpp
  src/h5md_salvage.cpp
  src/h5md_reader.cpp
  src/timeseries.cpp)
add_library(grancyl::formats ALIAS grancyl_formats)
set_target_properties(grancyl_formats PROPERTIES EXPORT_NAME formats)
target_include_directories(grancyl_formats
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/../include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(grancyl_formats PRIVATE HDF5::HDF5)
target_compile_features(grancyl_formats PUBLIC cxx_std_20)

# grancyl_io: checkpoints (the engine's full state), the scene's fields in HDF5, frames from the
# engine's particles, and `grancyl analyze`; on top of the formats.
add_library(grancyl_io
  src/scene_fields.cpp
  src/checkpoint.cpp
  src/checkpoint_rotation.cpp
  src/engine_frame.cpp
  src/analyze.cpp)
add_library(grancyl::io ALIAS grancyl_io)
set_target_properties(grancyl_io PROPERTIES EXPORT_NAME io)
target_include_directories(grancyl_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(grancyl_io PUBLIC grancyl_formats grancyl_engine PRIVATE HDF5::HDF5)
if(TARGET grancyl_scene_file)
  target_sources(grancyl_io PRIVATE src/checkpoint_scene.cpp)
  target_link_libraries(grancyl_io PUBLIC grancyl_scene_file)
endif()

# The build id stored in every file: version, commit (at configure time), compiler, build type.
find_package(Git QUIET)
set(GRANCYL_GIT_COMMIT "nogit")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _commit
    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _rc)
  if(_rc EQUAL 0 AND _commit)
    set(GRANCYL_GIT_COMMIT ${_commit})
  endif()
endif()
set_property(SOURCE src/build_info.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  GRANCYL_VERSION="${PROJECT_VERSION}"
  GRANCYL_BUILD_ID="grancyl ${PROJECT_VERSION} ${GRANCYL_GIT_COMMIT} ${CMAKE_CXX_COMPILER_ID}-${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_BUILD_TYPE}")

install(TARGETS grancyl_formats grancyl_io EXPORT grancylTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
