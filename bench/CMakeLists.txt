find_package(CLI11 CONFIG REQUIRED)
add_executable(bench_drum bench_drum.cpp)
target_link_libraries(bench_drum PRIVATE grancyl_engine grancyl_io grancyl_scene_file)
if(TARGET CLI11::CLI11)
  target_link_libraries(bench_drum PRIVATE CLI11::CLI11)
endif()

# Run time against error for dt (needs the PNG plotting library of client/).
if(TARGET grancyl_plot)
  add_executable(bench_accuracy accuracy.cpp)
  target_link_libraries(bench_accuracy PRIVATE grancyl_engine grancyl_plot CLI11::CLI11)
  target_include_directories(bench_accuracy PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine)
endif()

add_executable(bench_stability stability.cpp)
target_link_libraries(bench_stability PRIVATE grancyl_engine CLI11::CLI11)
