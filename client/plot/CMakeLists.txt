# grancyl_plot: PNG figures (space-time plots, S_a/S_r series, surface profiles) drawn with a
# built-in bitmap font; depends on libpng only.
find_package(PNG REQUIRED)

add_library(grancyl_plot
  src/canvas.cpp
  src/font5x7.cpp
  src/text.cpp
  src/colour_map.cpp
  src/axes.cpp
  src/legend.cpp
  src/png_file.cpp
  src/spacetime_figure.cpp
  src/series_figure.cpp
  src/surface_figure.cpp)
add_library(grancyl::plot ALIAS grancyl_plot)
target_include_directories(grancyl_plot PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(grancyl_plot PRIVATE PNG::PNG)
target_compile_features(grancyl_plot PUBLIC cxx_std_20)
