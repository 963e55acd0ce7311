# grancyl-client tests: the plotting library (unit) and the client binary against a real
# grancyld (integration, when that target exists).
if(TARGET grancyl_plot)
  find_package(PNG REQUIRED)
  add_executable(test_plot
    test_plot_primitives.cpp
    test_plot_figures.cpp)
  target_link_libraries(test_plot PRIVATE grancyl_plot PNG::PNG GTest::gtest_main)
  gtest_discover_tests(test_plot PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endif()
