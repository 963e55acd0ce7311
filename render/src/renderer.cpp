// The sphere renderer: camera set-up, filtering, z-buffered disc rasterisation, shading,
// cylinder outline and legend (docs/render.md).
#include "grancyl/render/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <stdexcept>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "grancyl/observables.hpp"
#include "grancyl/plot/text.hpp"

namespace grancyl::render {
namespace {

using Vec3 = std::array<double, 3>;

double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 scaled(const Vec3& a, double s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}
Vec3 minus(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
Vec3 normalized(const Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  if (!(n > 0) || !std::isfinite(n)) throw std::invalid_argument("zero or non-finite direction");
  return scaled(a, 1.0 / n);
}

struct Camera {
  Vec3 right, up, toward;
};

// Axes for a camera looking along -toward, with the drum axis (z) horizontal on screen where
// that is possible and screen-up having a non-negative y component.
Camera camera_towards(const Vec3& toward_in) {
  Camera c;
  c.toward = normalized(toward_in);
  const Vec3 z{0, 0, 1};
  const Vec3 zp = minus(z, scaled(c.toward, dot(z, c.toward)));
  if (dot(zp, zp) < 1e-8) {
    c.right = normalized(minus(Vec3{1, 0, 0}, scaled(c.toward, c.toward[0])));
  } else {
    c.right = normalized(zp);
  }
  c.up = cross(c.toward, c.right);
  if (c.up[1] < -1e-12) {
    c.right = scaled(c.right, -1);
    c.up = scaled(c.up, -1);
  }
  return c;
}

struct Disc {
  float px, py, r, w;  // supersampled pixel coordinates, radius and depth (pixel units)
  float cr, cg, cb;    // base colour, 0..1
  std::int32_t index;  // into the ParticleView
};

std::string fmt_num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// Legend text stays readable over bright grains: a shadow scale/2 pixels down and right first.
void draw_text_shadowed(plot::Canvas& img, int x, int y, std::string_view s, int scale, Rgb ink,
                        Rgb shadow) {
  const int d = std::max(1, scale / 2);
  plot::draw_text(img, x + d, y + d, s, shadow, scale);
  plot::draw_text(img, x, y, s, ink, scale);
}

int worker_count(int requested) {
#ifdef _OPENMP
  return requested > 0 ? requested : omp_get_max_threads();
#else
  (void)requested;
  return 1;
#endif
}

// ---- outline ------------------------------------------------------------------------------

struct Segment {
  double x0, y0, d0, x1, y1, d1;  // output pixel coordinates, depth in output pixel units
};

// Accumulates anti-aliased coverage of visible line parts into mask (max, not sum, so joints
// do not double up).
void rasterise_segment(const Segment& s, double half_width, const std::vector<float>& front,
                       double bias, int w, int h, std::vector<float>& mask) {
  const double len = std::hypot(s.x1 - s.x0, s.y1 - s.y0);
  const int pieces = std::max(1, static_cast<int>(std::ceil(len / 24.0)));
  for (int p = 0; p < pieces; ++p) {
    const double t0 = static_cast<double>(p) / pieces, t1 = static_cast<double>(p + 1) / pieces;
    const double ax = s.x0 + t0 * (s.x1 - s.x0), ay = s.y0 + t0 * (s.y1 - s.y0);
    const double bx = s.x0 + t1 * (s.x1 - s.x0), by = s.y0 + t1 * (s.y1 - s.y0);
    const double ad = s.d0 + t0 * (s.d1 - s.d0), bd = s.d0 + t1 * (s.d1 - s.d0);
    const double ext = half_width + 1.0;
    const int xa = std::max(0, static_cast<int>(std::floor(std::min(ax, bx) - ext)));
    const int xb = std::min(w - 1, static_cast<int>(std::ceil(std::max(ax, bx) + ext)));
    const int ya = std::max(0, static_cast<int>(std::floor(std::min(ay, by) - ext)));
    const int yb = std::min(h - 1, static_cast<int>(std::ceil(std::max(ay, by) + ext)));
    const double ex = bx - ax, ey = by - ay, ee = ex * ex + ey * ey;
    for (int y = ya; y <= yb; ++y)
      for (int x = xa; x <= xb; ++x) {
        const double qx = x + 0.5 - ax, qy = y + 0.5 - ay;
        const double t = ee > 0 ? std::clamp((qx * ex + qy * ey) / ee, 0.0, 1.0) : 0.0;
        const double dist = std::hypot(qx - t * ex, qy - t * ey);
        const double cov = std::clamp(half_width + 0.5 - dist, 0.0, 1.0);
        if (cov <= 0) continue;
        const std::size_t k = static_cast<std::size_t>(y) * w + x;
        const double depth = ad + t * (bd - ad);
        if (depth + bias < front[k]) continue;  // behind a grain
        mask[k] = std::max(mask[k], static_cast<float>(cov));
      }
  }
}

}  // namespace

// ---- names, colours -----------------------------------------------------------------------

std::string_view view_name(View v) {
  switch (v) {
    case View::kOblique:
      return "oblique";
    case View::kTop:
      return "top";
    case View::kBottom:
      return "bottom";
    case View::kAxial:
      return "axial";
    case View::kSlice:
      return "slice";
  }
  return "?";
}

std::optional<View> parse_view(std::string_view name) {
  for (View v : {View::kOblique, View::kTop, View::kBottom, View::kAxial, View::kSlice})
    if (view_name(v) == name) return v;
  return std::nullopt;
}

std::array<Rgb, 2> palette_colours(Palette p) {
  switch (p) {
    case Palette::kRedBlue:  // as the plots: red big(-rich), blue small(-rich)
      return {Rgb{52, 100, 222}, Rgb{206, 48, 40}};
    case Palette::kPaper:
      break;
  }
  return {Rgb{234, 184, 52}, Rgb{200, 202, 210}};  // gold small, silver big
}

std::optional<Palette> parse_palette(std::string_view name) {
  if (name == "paper" || name == "silver-gold") return Palette::kPaper;
  if (name == "red-blue" || name == "redblue") return Palette::kRedBlue;
  return std::nullopt;
}

Rgb colour_map(double t) {
  // Blue, cyan, green, yellow, red: bright enough at both ends to stay readable when shaded.
  static constexpr double kStops[5][3] = {{0.20, 0.32, 0.92},
                                          {0.15, 0.78, 0.90},
                                          {0.35, 0.85, 0.30},
                                          {0.97, 0.84, 0.18},
                                          {0.90, 0.18, 0.14}};
  if (!std::isfinite(t)) t = 0;
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int k = std::min(3, static_cast<int>(t));
  const double f = t - k;
  Rgb c;
  std::uint8_t* out[3] = {&c.r, &c.g, &c.b};
  for (int j = 0; j < 3; ++j)
    *out[j] = static_cast<std::uint8_t>(
        std::lround(255.0 * (kStops[k][j] + f * (kStops[k + 1][j] - kStops[k][j]))));
  return c;
}

// ---- filters ------------------------------------------------------------------------------

std::vector<std::uint8_t> filter_mask(const ParticleView& p, const DrumGeometry& drum,
                                      const Filters& f) {
  const std::size_t n = p.size();
  std::vector<std::uint8_t> keep(n, 1);
  std::vector<std::uint32_t> ids = f.ids;
  std::sort(ids.begin(), ids.end());
  const double lo_trim = f.end_trim * drum.length, hi_trim = (1.0 - f.end_trim) * drum.length;
  for (std::size_t i = 0; i < n; ++i) {
    bool k = true;
    if (f.species) {
      const int s = p.species.empty() ? 0 : std::min<int>(p.species[i], 1);
      k = k && s == *f.species;
    }
    const double z = p.z[i];
    if (f.z_min) k = k && z >= *f.z_min;
    if (f.z_max) k = k && z <= *f.z_max;
    if (f.end_trim > 0) k = k && z >= lo_trim && z <= hi_trim;
    if (k && !ids.empty()) {
      const std::uint32_t id = p.id.empty() ? static_cast<std::uint32_t>(i) : p.id[i];
      k = std::binary_search(ids.begin(), ids.end(), id);
    }
    keep[i] = k ? 1 : 0;
  }
  return keep;
}

std::string describe(const RenderOptions& o, const DrumGeometry& drum) {
  std::string s = upper(std::string(view_name(o.view))) + " VIEW";
  if (o.view == View::kSlice) {
    s += "  SLICE Z " + fmt_num(o.slice_z - 0.5 * o.slice_thickness) + "-" +
         fmt_num(o.slice_z + 0.5 * o.slice_thickness);
  }
  const Filters& f = o.filters;
  if (f.species) s += *f.species == 1 ? "  BIG ONLY" : "  SMALL ONLY";
  if (f.z_min || f.z_max) {
    s += "  Z " + fmt_num(f.z_min.value_or(0)) + "-" + fmt_num(f.z_max.value_or(drum.length));
  }
  if (f.end_trim > 0) s += "  ENDS " + fmt_num(f.end_trim) + "L REMOVED";
  if (!f.ids.empty()) s += "  " + std::to_string(f.ids.size()) + " SELECTED IDS";
  if (o.colour == ColourMode::kScalar && !o.scalar_label.empty())
    s += "  COLOUR " + upper(o.scalar_label);
  return s;
}

std::array<double, 2> RenderInfo::to_pixel(double x, double y, double z) const {
  const Vec3 p{x, y, z};
  return {(dot(p, right) - origin_u) * scale + 0.5 * width,
          0.5 * height - (dot(p, up) - origin_v) * scale};
}

// ---- the render ---------------------------------------------------------------------------

plot::Canvas render(const ParticleView& p, const DrumGeometry& drum, const RenderOptions& o,
                    RenderInfo* info_out) {
  const std::size_t n = p.size();
  if (p.y.size() != n || p.z.size() != n || (!p.diameter.empty() && p.diameter.size() != n) ||
      (!p.species.empty() && p.species.size() != n) || (!p.id.empty() && p.id.size() != n) ||
      (!p.scalar.empty() && p.scalar.size() != n))
    throw std::invalid_argument("render: particle arrays of different lengths");
  if (o.width < 16 || o.height < 16 || o.width > 16384 || o.height > 16384)
    throw std::invalid_argument("render: image size must be 16..16384 pixels each way");
  if (o.supersample < 1 || o.supersample > 4)
    throw std::invalid_argument("render: supersample must be 1..4");
  if (!(drum.diameter > 0) || !(drum.length > 0))
    throw std::invalid_argument("render: drum diameter and length must be positive");
  if (o.colour == ColourMode::kScalar && p.scalar.empty() && n > 0)
    throw std::invalid_argument("render: scalar colouring needs one scalar per particle");
  if (!(o.zoom > 0)) throw std::invalid_argument("render: zoom must be positive");
  if (o.view == View::kSlice && !(o.slice_thickness > 0))
    throw std::invalid_argument("render: slice thickness must be positive");

  RenderInfo info;
  info.total = n;
  const double R = 0.5 * drum.diameter, L = drum.length;

  // Camera.
  Camera cam;
  switch (o.view) {
    case View::kOblique:
      cam = camera_towards(o.oblique_from);
      break;
    case View::kTop:
    case View::kBottom: {
      double slope = 0;
      if (o.surface_slope) {
        slope = *o.surface_slope;
      } else {
        ConfigView c;
        c.x = p.x;
        c.y = p.y;
        c.z = p.z;
        c.diameter = p.diameter;
        c.species = p.species;
        c.drum_diameter = drum.diameter;
        c.drum_length = drum.length;
        const SurfaceFit fit = fit_free_surface(c);
        if (fit.valid) {
          slope = fit.slope;
          info.surface_fitted = true;
          info.surface_intercept = fit.intercept;
        }
      }
      info.surface_slope = slope;
      const double s = o.view == View::kTop ? 1.0 : -1.0;
      cam.toward = normalized(Vec3{-slope * s, s, 0});
      cam.right = {0, 0, 1};
      cam.up = cross(cam.toward, cam.right);
      break;
    }
    case View::kAxial:
    case View::kSlice:
      cam = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
      break;
  }

  // Framing: the drum's projected extent fills the area below the legend.
  const int W = o.width, H = o.height;
  const int text_scale = std::max(1, static_cast<int>(std::lround(H / 450.0)));
  std::vector<std::string> lines = o.legend_lines;
  Filters filters = o.filters;
  info.filter_text = describe(o, drum);
  const int margin = std::max(4, static_cast<int>(0.025 * std::min(W, H)));
  const int line_h = plot::text_height(text_scale) + 3 * text_scale;
  const int legend_h = o.legend ? static_cast<int>(lines.size() + 1) * line_h + margin / 2 : 0;
  const double area_x0 = margin, area_x1 = W - margin;
  const double area_y0 = margin + legend_h, area_y1 = H - margin;
  const double z_lo = o.view == View::kSlice ? o.slice_z - 0.5 * o.slice_thickness : 0.0;
  const double z_hi = o.view == View::kSlice ? o.slice_z + 0.5 * o.slice_thickness : L;
  auto half_extent = [&](const Vec3& e) {
    return std::abs(e[2]) * 0.5 * (z_hi - z_lo) + R * std::sqrt(std::max(0.0, 1 - e[2] * e[2])) +
           0.5;
  };
  const Vec3 mid{0, 0, 0.5 * (z_lo + z_hi)};
  const double hu = half_extent(cam.right), hv = half_extent(cam.up);
  const double scale = o.zoom * std::max(1e-9, std::min((area_x1 - area_x0) / (2 * hu),
                                                        (area_y1 - area_y0) / (2 * hv)));
  const double acx = 0.5 * (area_x0 + area_x1), acy = 0.5 * (area_y0 + area_y1);
  info.right = cam.right;
  info.up = cam.up;
  info.toward = cam.toward;
  info.scale = scale;
  info.width = W;
  info.height = H;
  info.origin_u = dot(mid, cam.right) + (0.5 * W - acx) / scale;
  info.origin_v = dot(mid, cam.up) - (0.5 * H - acy) / scale;

  // Filtering and colours.
  if (o.view == View::kSlice) {
    filters.z_min = std::max(filters.z_min.value_or(-INFINITY), z_lo);
    filters.z_max = std::min(filters.z_max.value_or(INFINITY), z_hi);
  }
  const std::vector<std::uint8_t> keep = filter_mask(p, drum, filters);
  double smin = INFINITY, smax = -INFINITY;
  if (o.colour == ColourMode::kScalar) {
    // Default range: 1st to 99th percentile of the drawn grains, so that a few grains in
    // flight do not wash out the rest.
    std::vector<double> vals;
    for (std::size_t i = 0; i < n; ++i)
      if (keep[i] && std::isfinite(p.scalar[i])) vals.push_back(p.scalar[i]);
    if (!vals.empty()) {
      const std::size_t lo = vals.size() / 100, hi = vals.size() - 1 - vals.size() / 100;
      std::nth_element(vals.begin(), vals.begin() + lo, vals.end());
      smin = vals[lo];
      std::nth_element(vals.begin(), vals.begin() + hi, vals.end());
      smax = vals[hi];
    }
    if (o.scalar_min) smin = *o.scalar_min;
    if (o.scalar_max) smax = *o.scalar_max;
    if (!std::isfinite(smin)) smin = 0;
    if (!std::isfinite(smax) || smax <= smin) smax = smin + 1;
    info.scalar_min = smin;
    info.scalar_max = smax;
  }

  const int ss = o.supersample;
  const int SW = W * ss, SH = H * ss;
  const double sscale = scale * ss;
  std::vector<Disc> discs;
  discs.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    const Vec3 r{p.x[i], p.y[i], p.z[i]};
    if (!std::isfinite(r[0]) || !std::isfinite(r[1]) || !std::isfinite(r[2])) continue;
    const double d = p.diameter.empty() ? 1.0 : p.diameter[i];
    if (!(d > 0) || !std::isfinite(d)) continue;
    Disc c;
    c.px = static_cast<float>(((dot(r, cam.right) - info.origin_u) * scale + 0.5 * W) * ss);
    c.py = static_cast<float>((0.5 * H - (dot(r, cam.up) - info.origin_v) * scale) * ss);
    c.r = static_cast<float>(std::max(0.6, 0.5 * d * sscale));
    c.w = static_cast<float>(dot(r, cam.toward) * sscale);
    Rgb base;
    if (o.colour == ColourMode::kScalar) {
      base = colour_map((p.scalar[i] - smin) / (smax - smin));
    } else {
      base = o.species_colour[p.species.empty() ? 0 : std::min<int>(p.species[i], 1)];
    }
    c.cr = base.r / 255.0f;
    c.cg = base.g / 255.0f;
    c.cb = base.b / 255.0f;
    c.index = static_cast<std::int32_t>(i);
    if (c.px + c.r < 0 || c.py + c.r < 0 || c.px - c.r > SW || c.py - c.r > SH) continue;
    discs.push_back(c);
  }
  info.drawn = 0;
  for (std::uint8_t k : keep) info.drawn += k;
  // Nearest first, so most hidden pixels fail the depth test before the square root.
  std::sort(discs.begin(), discs.end(), [](const Disc& a, const Disc& b) {
    return a.w > b.w || (a.w == b.w && a.index < b.index);
  });
  float wmin = INFINITY, wmax = -INFINITY;
  for (const Disc& c : discs) {
    wmin = std::min(wmin, c.w - c.r);
    wmax = std::max(wmax, c.w + c.r);
  }

  // Rasterisation and shading band by band (kBand output rows each): a band's depth and
  // owner buffers stay in cache, and each band is one thread's, so the picture does not depend
  // on the thread count.
  constexpr int kBand = 16;
  const int nbands = (H + kBand - 1) / kBand;
  const int band_ss = kBand * ss;
  std::vector<std::vector<std::int32_t>> band_discs(nbands);
  for (std::size_t k = 0; k < discs.size(); ++k) {
    const Disc& c = discs[k];
    const int b0 = std::clamp(static_cast<int>(std::floor((c.py - c.r) / band_ss)), 0, nbands - 1);
    const int b1 = std::clamp(static_cast<int>(std::floor((c.py + c.r) / band_ss)), 0, nbands - 1);
    for (int b = b0; b <= b1; ++b) band_discs[b].push_back(static_cast<std::int32_t>(k));
  }

  plot::Canvas img(W, H, o.background);
  std::vector<float> front;  // nearest depth per output pixel (output pixel units), for outline
  if (o.outline) front.assign(static_cast<std::size_t>(W) * H, -INFINITY);
  const bool want_visible = info_out != nullptr;
  if (want_visible) info.visible.assign(static_cast<std::size_t>(W) * H, -1);
  const Vec3 light = normalized(Vec3{-0.45, 0.6, 0.66});
  const Vec3 half = normalized(Vec3{light[0], light[1], light[2] + 1.0});
  const float lx = static_cast<float>(light[0]), ly = static_cast<float>(light[1]),
              lz = static_cast<float>(light[2]);
  const float hx = static_cast<float>(half[0]), hy = static_cast<float>(half[1]),
              hz = static_cast<float>(half[2]);
  constexpr float kAmbient = 0.22f, kDiffuse = 0.78f, kSpecular = 0.32f;
  const float cue = static_cast<float>(std::clamp(o.depth_cue, 0.0, 1.0));
  const float wspan = wmax > wmin ? wmax - wmin : 1.0f;
  const float bg[3] = {o.background.r / 255.0f, o.background.g / 255.0f, o.background.b / 255.0f};
  const float out_scale = 255.0f / static_cast<float>(ss * ss);
  const int threads = worker_count(o.threads);

#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    std::vector<float> depth(static_cast<std::size_t>(band_ss) * SW);
    std::vector<std::int32_t> owner(static_cast<std::size_t>(band_ss) * SW);
#pragma omp for schedule(dynamic, 1)
    for (int b = 0; b < nbands; ++b) {
      const int y_lo = b * band_ss, y_hi = std::min(SH, y_lo + band_ss) - 1;
      std::fill(depth.begin(), depth.end(), -INFINITY);
      std::fill(owner.begin(), owner.end(), -1);
      for (std::int32_t k : band_discs[b]) {
        const Disc& c = discs[k];
        const float r2 = c.r * c.r, front_z = c.w + c.r;
        const int ya = std::max(y_lo, static_cast<int>(std::ceil(c.py - c.r - 0.5f)));
        const int yb = std::min(y_hi, static_cast<int>(std::floor(c.py + c.r - 0.5f)));
        for (int y = ya; y <= yb; ++y) {
          const float dy = y + 0.5f - c.py, dy2 = dy * dy;
          if (dy2 > r2) continue;
          const float hw = std::sqrt(r2 - dy2);
          const int xa = std::max(0, static_cast<int>(std::ceil(c.px - hw - 0.5f)));
          const int xb = std::min(SW - 1, static_cast<int>(std::floor(c.px + hw - 0.5f)));
          float* drow = depth.data() + static_cast<std::size_t>(y - y_lo) * SW;
          std::int32_t* orow = owner.data() + static_cast<std::size_t>(y - y_lo) * SW;
          for (int x = xa; x <= xb; ++x) {
            if (drow[x] >= front_z) continue;
            const float dx = x + 0.5f - c.px;
            const float h2 = r2 - dy2 - dx * dx;
            if (h2 < 0) continue;
            const float z = c.w + std::sqrt(h2);
            if (z > drow[x]) {
              drow[x] = z;
              orow[x] = k;
            }
          }
        }
      }
      // Shading, averaged over each pixel's samples.
      const int oy_lo = b * kBand, oy_hi = std::min(H, oy_lo + kBand);
      for (int y = oy_lo; y < oy_hi; ++y) {
        for (int x = 0; x < W; ++x) {
          float acc[3] = {0, 0, 0};
          float fr = -INFINITY;
          for (int sy = 0; sy < ss; ++sy)
            for (int sx = 0; sx < ss; ++sx) {
              const std::size_t q =
                  static_cast<std::size_t>(y * ss + sy - y_lo) * SW + (x * ss + sx);
              const std::int32_t k = owner[q];
              if (k < 0) {
                acc[0] += bg[0];
                acc[1] += bg[1];
                acc[2] += bg[2];
                continue;
              }
              const Disc& c = discs[k];
              const float inv_r = 1.0f / c.r;
              const float nx = (x * ss + sx + 0.5f - c.px) * inv_r;
              const float ny = -(y * ss + sy + 0.5f - c.py) * inv_r;
              const float nz = std::sqrt(std::max(0.0f, 1.0f - nx * nx - ny * ny));
              const float ndl = std::max(0.0f, nx * lx + ny * ly + nz * lz);
              float spec = std::max(0.0f, nx * hx + ny * hy + nz * hz);
              spec *= spec;
              spec *= spec;
              spec *= spec;
              spec *= spec;
              spec *= spec;  // ^32
              const float dim = 1.0f - cue * (wmax - depth[q]) / wspan;
              const float diffuse = (kAmbient + kDiffuse * ndl) * dim;
              const float hl = kSpecular * spec * dim;
              acc[0] += std::min(1.0f, c.cr * diffuse + hl);
              acc[1] += std::min(1.0f, c.cg * diffuse + hl);
              acc[2] += std::min(1.0f, c.cb * diffuse + hl);
              fr = std::max(fr, depth[q]);
            }
          const std::size_t o_idx = static_cast<std::size_t>(y) * W + x;
          std::uint8_t* px = img.pixel_data() + o_idx * 3;
          for (int j = 0; j < 3; ++j)
            px[j] = static_cast<std::uint8_t>(std::min(255.0f, acc[j] * out_scale + 0.5f));
          if (o.outline) front[o_idx] = fr / static_cast<float>(ss);
          if (want_visible) {
            const std::int32_t centre =
                owner[static_cast<std::size_t>(y * ss + ss / 2 - y_lo) * SW + (x * ss + ss / 2)];
            info.visible[o_idx] = centre < 0 ? -1 : discs[centre].index;
          }
        }
      }
    }
  }

  // Faint cylinder outline: the end circles and the two silhouette lines, hidden where grains
  // are in front of them.
  if (o.outline) {
    std::vector<float> mask(static_cast<std::size_t>(W) * H, 0.0f);
    auto project = [&](const Vec3& r, double& px, double& py, double& d) {
      px = (dot(r, cam.right) - info.origin_u) * scale + 0.5 * W;
      py = 0.5 * H - (dot(r, cam.up) - info.origin_v) * scale;
      d = dot(r, cam.toward) * scale;
    };
    std::vector<Segment> segs;
    const bool end_on = std::abs(cam.toward[2]) > 0.999;
    std::vector<double> ends = end_on ? std::vector<double>{cam.toward[2] > 0 ? z_hi : z_lo}
                                      : std::vector<double>{z_lo, z_hi};
    constexpr int kCircle = 180;
    for (double ze : ends)
      for (int k = 0; k < kCircle; ++k) {
        const double a0 = 2 * M_PI * k / kCircle, a1 = 2 * M_PI * (k + 1) / kCircle;
        Segment s{};
        project({R * std::cos(a0), R * std::sin(a0), ze}, s.x0, s.y0, s.d0);
        project({R * std::cos(a1), R * std::sin(a1), ze}, s.x1, s.y1, s.d1);
        segs.push_back(s);
      }
    if (!end_on) {
      const double th = std::atan2(-cam.toward[0], cam.toward[1]);
      for (double a : {th, th + M_PI}) {
        Segment s{};
        project({R * std::cos(a), R * std::sin(a), z_lo}, s.x0, s.y0, s.d0);
        project({R * std::cos(a), R * std::sin(a), z_hi}, s.x1, s.y1, s.d1);
        segs.push_back(s);
      }
    }
    const double half_width = 0.5 * std::max(1.0, H / 700.0);
    for (const Segment& s : segs) rasterise_segment(s, half_width, front, scale, W, H, mask);
    const Rgb line{150, 162, 185};
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const float m = mask[static_cast<std::size_t>(y) * W + x];
        if (m > 0) img.blend(x, y, line, 0.45 * m);
      }
  }

  // Legend: the caller's lines, then the view/filter line with the count drawn.
  if (o.legend) {
    lines.push_back(info.filter_text + "  " + std::to_string(info.drawn) + " GRAINS");
    const Rgb ink{225, 226, 232}, shadow{0, 0, 0};
    int y = margin;
    for (const std::string& l : lines) {
      draw_text_shadowed(img, margin, y, upper(l), text_scale, ink, shadow);
      y += line_h;
    }
    if (o.colour == ColourMode::kScalar) {
      // Colour bar at the top right: label, min, gradient, max.
      const int bar_w = 180 * text_scale, bar_h = plot::text_height(text_scale);
      const std::string lo = fmt_num(smin), hi = fmt_num(smax);
      const int x_hi = W - margin - plot::text_width(hi, text_scale);
      const int bar_x1 = x_hi - 3 * text_scale, bar_x0 = bar_x1 - bar_w;
      const int x_lo = bar_x0 - 3 * text_scale - plot::text_width(lo, text_scale);
      draw_text_shadowed(img, x_hi, margin, hi, text_scale, ink, shadow);
      draw_text_shadowed(img, x_lo, margin, lo, text_scale, ink, shadow);
      for (int bx = std::max(0, bar_x0); bx < std::min(W, bar_x1); ++bx) {
        const Rgb c = colour_map(static_cast<double>(bx - bar_x0) / std::max(1, bar_w - 1));
        for (int by = margin; by < std::min(H, margin + bar_h); ++by) img.set(bx, by, c);
      }
      if (!o.scalar_label.empty()) {
        const std::string lab = upper(o.scalar_label);
        draw_text_shadowed(img, x_lo - plot::text_width("  " + lab, text_scale), margin, lab,
                           text_scale, ink, shadow);
      }
    }
  }

  if (info_out) *info_out = std::move(info);
  return img;
}

}  // namespace grancyl::render
