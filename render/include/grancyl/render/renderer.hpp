// Pictures of the drum: a small z-buffered sphere renderer (docs/render.md).
//
// Every particle is a sphere at its true diameter, projected orthographically and rasterised as
// a disc whose per-pixel depth comes from the sphere equation, so interpenetrating grains meet
// along the right curve. Shading is Lambert plus a little specular from one light, with a mild
// depth cue. Coordinates are the engine's: drum axis along z (z in [0, L]) through x = y = 0,
// gravity along -y.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grancyl/plot/canvas.hpp"

namespace grancyl::render {

using plot::Rgb;

// One configuration, read-only; all spans have the same length except those left empty.
struct ParticleView {
  std::span<const double> x, y, z;
  std::span<const double> diameter;       // empty: 1 for every particle
  std::span<const std::uint8_t> species;  // 0 small, 1 big; empty: all small
  std::span<const std::uint32_t> id;      // stable ids; empty: the index is the id
  std::span<const double> scalar;         // ColourMode::kScalar values (speed, spin, ...)
  std::size_t size() const { return x.size(); }
};

struct DrumGeometry {
  double diameter = 30.0;  // D
  double length = 120.0;   // L
};

enum class View {
  kOblique,  // the whole drum from RenderOptions::oblique_from, drum axis horizontal
  kTop,      // looking down the normal of the fitted free surface
  kBottom,   // looking up at the bed from below, opposite to kTop
  kAxial,    // along the axis, from the z = L end
  kSlice,    // along the axis, only the slab |z - slice_z| <= slice_thickness / 2
};
std::string_view view_name(View v);  // "oblique", "top", ...
std::optional<View> parse_view(std::string_view name);

// Which particles are drawn: all conditions must hold (particle centres are tested).
struct Filters {
  std::optional<int> species;          // 0 small, 1 big
  std::optional<double> z_min, z_max;  // axial range, absolute z
  double end_trim = 0;                 // drop centres within end_trim * L of either end
  std::vector<std::uint32_t> ids;      // only these particle ids (any order); empty: all
  bool empty() const { return !species && !z_min && !z_max && !(end_trim > 0) && ids.empty(); }
};

enum class ColourMode {
  kSpecies,  // species_colour[species]
  kScalar,   // ParticleView::scalar through the colour map, over [scalar_min, scalar_max]
};

// Species colours [small, big]: the paper's gold (small) and silver (big), or red and blue.
enum class Palette { kPaper, kRedBlue };
std::array<Rgb, 2> palette_colours(Palette p);
std::optional<Palette> parse_palette(std::string_view name);  // "paper", "red-blue"

// The scalar colour map (blue, cyan, green, yellow, red) at t in [0, 1] (clamped).
Rgb colour_map(double t);

struct RenderOptions {
  View view = View::kOblique;
  int width = 1600, height = 900;
  int supersample = 2;                                   // samples per pixel along each axis (1..4)
  std::array<double, 3> oblique_from{-0.55, 0.75, 0.9};  // towards the camera, kOblique
  double slice_z = 60.0;                                 // kSlice: slab centre
  double slice_thickness = 3.6;                          // kSlice: slab thickness
  std::optional<double> surface_slope;  // kTop / kBottom: skip the fit, use this dy/dx
  double zoom = 1.0;                    // > 1 magnifies about the image centre
  Filters filters;

  ColourMode colour = ColourMode::kSpecies;
  std::array<Rgb, 2> species_colour = palette_colours(Palette::kPaper);
  std::optional<double> scalar_min, scalar_max;  // default: 1st-99th percentile of the drawn
  std::string scalar_label;                      // colour-bar caption ("SPEED")

  Rgb background{12, 14, 20};
  double depth_cue = 0.3;  // darkening of the farthest grains, 0..1
  bool outline = true;     // faint cylinder outline (ends and silhouette)
  bool legend = true;
  std::vector<std::string> legend_lines;  // caller's lines first (run id, revolution);
                                          // a view/filter line is appended
  int threads = 0;                        // 0: OpenMP's default; 1: this thread only
};

// What a render did, for callers and tests.
struct RenderInfo {
  std::size_t total = 0, drawn = 0;  // particles given / passing the filters
  bool surface_fitted = false;       // kTop / kBottom: fit_free_surface succeeded
  double surface_slope = 0, surface_intercept = 0;
  double scalar_min = 0, scalar_max = 0;          // kScalar: the range the colour map spans
  std::array<double, 3> right{}, up{}, toward{};  // camera axes (toward: to the viewer)
  double scale = 0;                               // output pixels per unit length
  double origin_u = 0, origin_v = 0;              // scene coordinates at the image centre
  int width = 0, height = 0;
  std::string filter_text;  // the legend's view/filter line
  // Per output pixel (row-major): index into the ParticleView of the particle seen at the
  // pixel centre, -1 for background.
  std::vector<std::int32_t> visible;

  // Output pixel coordinates (x right, y down; pixel (i, j) spans [i, i+1) x [j, j+1)) of a
  // point of the scene.
  std::array<double, 2> to_pixel(double x, double y, double z) const;
};

// Renders one configuration. Throws std::invalid_argument for unusable options (size, spans of
// different lengths, kScalar without scalars).
plot::Canvas render(const ParticleView& particles, const DrumGeometry& drum,
                    const RenderOptions& options, RenderInfo* info = nullptr);

// Which particles pass the filters (one flag per particle).
std::vector<std::uint8_t> filter_mask(const ParticleView& particles, const DrumGeometry& drum,
                                      const Filters& filters);

// The legend's line for a view and its filters, e.g. "TOP VIEW  BIG ONLY  Z 24-216".
std::string describe(const RenderOptions& options, const DrumGeometry& drum);

}  // namespace grancyl::render
