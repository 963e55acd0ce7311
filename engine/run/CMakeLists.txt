# grancyl_run: drives a Simulation through a planned run with its HDF5 outputs.
add_library(grancyl_run run_driver.cpp initial_file.cpp output_sizes.cpp)
add_library(grancyl::run ALIAS grancyl_run)
set_target_properties(grancyl_run PROPERTIES EXPORT_NAME run)
target_include_directories(grancyl_run PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grancyl_run PUBLIC grancyl_engine grancyl_io grancyl_scene_file)
install(TARGETS grancyl_run EXPORT grancylTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
