# grancyl_plot tests: drawing primitives, text, PNG files and the figures, decoded with libpng
# and checked pixel by pixel.
if(NOT TARGET grancyl_plot)
  return()
endif()
find_package(PNG REQUIRED)
add_executable(test_plot
  test_plot_primitives.cpp
  test_plot_figures.cpp)
target_link_libraries(test_plot PRIVATE grancyl_plot PNG::PNG GTest::gtest_main)
gtest_discover_tests(test_plot PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
