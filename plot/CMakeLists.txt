# grancyl_plot: an RGB canvas, its PNG file form, a built-in 5x7 bitmap font, and the figures
# drawn with them (space-time plots, S_a/S_r series, surface profiles). Depends on libpng only;
# grancyl-client draws its plots with it and grancyl_render its pictures.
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
