# Renderer tests (render/): pictures checked through decoded PNGs and the visible-particle map.
if(NOT TARGET grancyl_render)
  return()
endif()
find_package(CLI11 CONFIG REQUIRED)
add_executable(test_render test_render.cpp test_render_files.cpp)
# The engine only to make the input files (default_scene); the renderer itself needs none.
target_link_libraries(test_render PRIVATE grancyl_render grancyl_engine CLI11::CLI11 GTest::gtest_main)
gtest_discover_tests(test_render PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
