// The checks every scene passes before a run, on the Scene itself (so scenes built from
// protobuf get the same): ranges, named with the key and the allowed range, and rules that
// join fields (a drum the grains fit in, a fill that can be placed, a grid of bounded size).
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "grancyl/fill.hpp"
#include "grancyl/observables.hpp"
#include "grancyl/scene_file.hpp"
#include "grancyl/scene_warnings.hpp"
#include "neighbour_list.hpp"
#include "scene_text.hpp"

namespace grancyl {

namespace {

using detail::scene_text::check_int;
using detail::scene_text::format_approx;
using detail::scene_text::format_number;
using detail::scene_text::format_vec3;
using detail::scene_text::quote;
using detail::scene_text::reject;
using detail::scene_text::reject_key;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kMaxParticles = 50'000'000;
// Random close packing of spheres is about 0.64; beyond 0.62 of the effective volume a
// lattice fill cannot be placed without large overlaps.
constexpr double kMaxPackingFraction = 0.62;
constexpr int kMaxThreads = 4096;
constexpr int kMaxCheckpointsKept = 1000;
constexpr std::size_t kMaxAuthorBytes = 1024;
// Slices per axial profile and bins per radial one: every sample stores a row of each.
constexpr double kMaxProfileBins = 100'000;

// An interval with open or closed ends, printed the way the messages show ranges.
struct Interval {
  double lo, hi;
  bool lo_open, hi_open;

  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string str() const {
    return std::string(lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) +
           (hi_open ? ")" : "]");
  }
};
constexpr Interval kPositive{0, kInf, true, true};
constexpr Interval kNonNegative{0, kInf, false, true};
constexpr Interval kAnyFinite{-kInf, kInf, true, true};
constexpr Interval kFrictionRange{0, 10, false, false};

// `why` explains a bound derived from other settings, so the user knows what to change.
void check_real(const std::string& key, double v, Interval range, std::string_view why = {}) {
  if (!std::isfinite(v)) reject(key, format_number(v), "must be a finite number");
  if (!range.contains(v)) {
    std::string reason = "allowed range " + range.str();
    if (!why.empty()) reason += " (" + std::string(why) + ")";
    reject(key, format_number(v), reason);
  }
}

// Largest nominal particle diameter, max(1, b) d_s: big grains are b d_s at the top of their
// size range (smaller than the small ones when b < 1).
double max_diameter(const FillParams& f) {
  return std::max(1.0, f.b) * kSmallDiameter;
}

// The largest grain the run will hold: a particle list's own, else a lattice fill's b d_s.
double largest_diameter(const Scene& s) {
  if (s.fill.initial != InitialState::kParticleList) return max_diameter(s.fill);
  double d = 0;
  for (const ParticleSpec& p : s.fill.particles)
    if (std::isfinite(p.diameter)) d = std::max(d, p.diameter);
  return d > 0 ? d : max_diameter(s.fill);
}

void reject_control_characters(const std::string& key, const std::string& text) {
  for (const char c : text) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      reject(key, quote(text), "must not contain control characters");
  }
}

void validate_name(const std::string& name) {
  if (name.empty()) reject_key("name", "must not be empty");
  reject_control_characters("name", name);
}

void validate_run(const Scene& s) {
  validate_name(s.name);
  check_real("dt", s.dt, {0, 0.1, true, false});
  check_real("gravity", s.gravity, kNonNegative);
  check_real("revolutions", s.revolutions, kPositive);
  check_int("threads", s.threads, 0, kMaxThreads, "0: all available cores");
}

// The cell list must stay within detail::kMaxGridCells cells of (d_max + skin) / kReach; the
// message gives the largest L for the given D, or D for the given L, that keeps it.
void validate_grid_size(const Scene& s) {
  const DrumParams& d = s.drum;
  const double cutoff = largest_diameter(s) + s.neighbour.skin;
  if (detail::grid_fits(d.diameter, d.length, d.periodic, cutoff)) return;
  const double cell = cutoff / detail::NeighbourList::kReach;
  const double cells = detail::grid_cells(d.diameter, d.length, d.periodic, cutoff);
  const double across = std::ceil(d.diameter / cell);
  const double along = cells / (across * across);
  const double layers = std::floor(detail::kMaxGridCells / (across * across));
  const std::string why = "the cell list (cells of edge " + format_approx(cell) + ") would need " +
                          format_approx(cells) + " cells, more than 2^30";
  // The largest value that fits, stepped down past any rounding in ceil(value / cell).
  const auto largest = [&](double v, auto fits) {
    while (v > 0 && !fits(v)) v = std::nextafter(v, 0.0);
    return v;
  };
  // Name the longer dimension, unless no length would fit this diameter.
  const double min_layers = d.periodic ? 2 * detail::NeighbourList::kReach + 2 : 1;
  // The smallest diameter the drum checks allow (validate_drum): below it no D fits.
  const double d_least = 2 * max_diameter(s.fill) + 1;
  const auto l_max_at = [&](double diameter) {
    const double a = std::ceil(diameter / cell);
    return largest(std::floor(detail::kMaxGridCells / (a * a)) * cell,
                   [&](double v) { return detail::grid_fits(diameter, v, d.periodic, cutoff); });
  };
  if (layers < min_layers || d.diameter > d.length) {
    const double d_max =
        largest(std::floor(std::sqrt(detail::kMaxGridCells / along)) * cell,
                [&](double v) { return detail::grid_fits(v, d.length, d.periodic, cutoff); });
    if (d_max > d_least)
      reject("drum.diameter", format_number(d.diameter),
             "with drum.length = " + format_number(d.length) + " " + why +
                 "; allowed range for this length: at most " + format_number(d_max));
    // No allowed diameter fits this length: the length must shrink.
    reject("drum.length", format_number(d.length),
           "with drum.diameter = " + format_number(d.diameter) + " " + why +
               "; no drum.diameter fits this length: at the smallest diameter, " +
               format_approx(d_least) + ", drum.length may be at most " +
               format_approx(l_max_at(d_least)));
  }
  const double l_max = l_max_at(d.diameter);
  reject("drum.length", format_number(d.length),
         "with drum.diameter = " + format_number(d.diameter) + " " + why +
             "; allowed range for this diameter: at most " + format_number(l_max));
}

void validate_drum(const Scene& s) {
  const DrumParams& d = s.drum;
  const double big = max_diameter(s.fill);
  check_real("drum.diameter", d.diameter, {2 * big + 1, kInf, true, true},
             "more than 2 d_max + 1, d_max = max(1, b) d_s the largest nominal diameter, so the "
             "largest particles fit inside the soft wall");
  if (d.periodic) {
    // The cell list must tile the period with the stencil never meeting a pair from both
    // sides (neighbour_list.hpp): about 3 interaction ranges d_max + skin.
    const double cutoff = largest_diameter(s) + s.neighbour.skin;
    check_real("drum.length", d.length, kPositive);
    if (!detail::periodic_length_fits(d.length, cutoff))
      reject("drum.length", format_number(d.length),
             "allowed range [" + format_number(3 * cutoff) +
                 ", inf) (periodic: at least 3 (d_max + skin), d_max the largest grain "
                 "diameter, so that no pair meets across the seam twice)");
  } else {
    check_real("drum.length", d.length, {big + 1, kInf, true, true},
               "more than d_max + 1, d_max = max(1, b) d_s the largest nominal diameter, so the "
               "largest particles fit between the soft end caps");
  }
  validate_grid_size(s);
  check_real("drum.omega", d.omega, kAnyFinite);
  if (d.omega == 0)
    reject("drum.omega", "0",
           "must be non-zero: the run length is counted in revolutions (negative turns the "
           "drum the other way)");
  if (d.wall == WallKind::kGrains) {
    // The lattice's holes let through a sphere of about (sqrt 2 - 1) d_w: keep that below the
    // smallest grain (d_s - 0.2 = 0.92 in a Table I fill; b (d_s - 0.2) when b < 1).
    check_real("drum.wall_grain_diameter", d.wall_grain_diameter, {0.2, 2.0, false, false},
               "so that no grain fits through the lattice's holes (about 0.41 d_w wide)");
    const double d_min = smallest_diameter(s);
    const double hole = (std::numbers::sqrt2 - 1) * d.wall_grain_diameter;
    if (hole >= d_min)
      reject("drum.wall_grain_diameter", format_number(d.wall_grain_diameter),
             "allowed range [0.2, " + format_number(d_min / (std::numbers::sqrt2 - 1)) +
                 ") for this fill: the lattice's holes, about 0.41 d_w wide, must stay below "
                 "its smallest grain, d = " +
                 format_number(d_min));
  }
}

// Exactly one of n / rho for lattice fills; none where the particles come from elsewhere.
void validate_count_source(const FillParams& f) {
  const bool lattice =
      f.initial == InitialState::kMixed || f.initial == InitialState::kPresegregated;
  const std::string initial = quote(initial_name(f.initial));
  if (lattice) {
    if (f.n && f.rho) reject_key("fill.rho", "give only one of fill.n and fill.rho");
    if (!f.n && !f.rho)
      reject_key("fill.n", "one of fill.n or fill.rho is required for fill.initial = " + initial);
  } else {
    const std::string why = "not used with fill.initial = " + initial + ", which sets N itself";
    if (f.n) reject_key("fill.n", why);
    if (f.rho) reject_key("fill.rho", why);
  }
  if (f.initial != InitialState::kParticleList && !f.particles.empty())
    reject_key("particles", "a particle list is given but fill.initial = " + initial +
                                " (use initial = \"particles\")");
  if (f.initial == InitialState::kParticleList && f.particles.empty())
    reject_key("particles", "fill.initial = \"particles\" needs at least one [[particles]] entry");
  if (f.initial != InitialState::kFromFile && !f.from_file.empty())
    reject_key("fill.from_file",
               "given but fill.initial = " + initial + " (use initial = \"file\")");
  if (f.initial == InitialState::kFromFile && f.from_file.empty())
    reject_key("fill.from_file", "required for fill.initial = \"file\": a snapshot or checkpoint");
}

// The lattice fill must be placeable: N in range and N v_mean <= 0.62 V_eff.
void validate_lattice_count(const Scene& s) {
  const FillParams& f = s.fill;
  const std::string key = f.n ? "fill.n" : "fill.rho";
  const std::string shown = f.n ? std::to_string(*f.n) : format_number(*f.rho);
  if (f.n) check_int(key, *f.n, 1, kMaxParticles);
  if (f.rho) check_real(key, *f.rho, {0, 0.7, true, false});

  const std::int64_t n = resolved_particle_count(s);
  if (n < 1 || n > kMaxParticles)
    reject(key, shown,
           "gives N = " + std::to_string(n) + " particles; allowed N range [1, " +
               std::to_string(kMaxParticles) + "]");
  const double v_mean = nominal_mean_volume(f);
  const double capacity = kMaxPackingFraction * effective_drum_volume(s.drum);
  const double solid = static_cast<double>(n) * v_mean;
  if (solid > capacity) {
    reject(key, shown,
           "the particles cannot fit: N v_mean = " + format_approx(solid) + " exceeds " +
               format_number(kMaxPackingFraction) + " of the effective drum volume (" +
               format_approx(capacity) + "); at most N = " +
               std::to_string(static_cast<std::int64_t>(capacity / v_mean)) + " fit");
  }
}

void validate_fill(const Scene& s) {
  const FillParams& f = s.fill;
  if (f.big_fraction) check_real("fill.big_fraction", *f.big_fraction, {0, 1, false, false});
  // Only a presegregated start uses blocks; there each must hold a big particle's length.
  if (f.initial == InitialState::kPresegregated) {
    // Blocks alternate small, big, small, ...: one block would hold no big grain.
    const auto max_blocks = static_cast<std::int64_t>(s.drum.length / max_diameter(f));
    if (max_blocks < 2)
      reject("fill.blocks", std::to_string(f.blocks),
             "a presegregated start needs at least 2 blocks, each at least max(1, b) d_s long, and "
             "drum.length = " +
                 format_number(s.drum.length) + " holds fewer");
    check_int("fill.blocks", f.blocks, 2, max_blocks,
              "at least one small and one big block, each at least max(1, b) d_s long");
  } else {
    check_int("fill.blocks", f.blocks, 1, INT_MAX);
  }
  check_real("fill.initial_speed", f.initial_speed, kNonNegative);
  validate_count_source(f);
  if (f.initial == InitialState::kMixed || f.initial == InitialState::kPresegregated)
    validate_lattice_count(s);
}

void validate_particle(const Scene& s, const ParticleSpec& p, std::size_t i) {
  const std::string path = "particles[" + std::to_string(i) + "]";
  const auto vec_ok = [](const std::array<double, 3>& a) {
    return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]);
  };
  if (!vec_ok(p.r)) reject(path + ".r", format_vec3(p.r), "components must be finite numbers");
  if (!vec_ok(p.v)) reject(path + ".v", format_vec3(p.v), "components must be finite numbers");
  if (!vec_ok(p.w)) reject(path + ".w", format_vec3(p.w), "components must be finite numbers");
  check_real(path + ".diameter", p.diameter, kPositive);
  // A grain wider than the drum fits nowhere: name its diameter, not its position.
  if (!(p.diameter < s.drum.diameter))
    reject(path + ".diameter", format_number(p.diameter),
           "allowed range (0, " + format_number(s.drum.diameter) +
               ") (below D = drum.diameter, or it fits nowhere in the drum)");
  if (!s.drum.periodic && !(p.diameter < s.drum.length))
    reject(path + ".diameter", format_number(p.diameter),
           "allowed range (0, " + format_number(s.drum.length) +
               ") (below L = drum.length, or it fits nowhere between the end caps)");
  if (p.species != kSmall && p.species != kBig)
    reject(path + ".species", std::to_string(int(p.species)), "must be \"small\" or \"big\"");

  const double r_max = s.drum.diameter / 2 - p.diameter / 2;
  const double r = std::hypot(p.r[0], p.r[1]);
  if (!(r < r_max))
    reject(path + ".r", format_vec3(p.r),
           "outside the drum: distance from the axis " + format_approx(r) +
               " must be below D/2 - d/2 = " + format_approx(r_max));
  // A flat cap pushes while a centre is within d of it; the same half-diameter margin as the
  // curved wall keeps the start below the overlap that counts as a blow-up.
  const double z_lo = p.diameter / 2, z_hi = s.drum.length - p.diameter / 2;
  if (!s.drum.periodic && !(p.r[2] > z_lo && p.r[2] < z_hi))
    reject(path + ".r", format_vec3(p.r),
           "outside the drum: z must lie in (d/2, L - d/2) = (" + format_approx(z_lo) + ", " +
               format_approx(z_hi) + ")");
}

// Pairs that overlap by kBlowUpOverlap of their contact diameter or more: the run would abort
// as a blow-up at its first step; z by minimum image in a periodic drum. Such a pair is at most
// (d_i + d_j) / 4 apart, so each grain looks for the grains no larger than itself within half
// its diameter, in cells of edge h: half the smallest diameter, but at least d_max / 64, so
// that the largest grain searches at most 65^3 cells and a grain of the smallest size 27. The
// cells are sorted indices, not a grid: lists can be sparse, and a from_file start large.
void validate_particle_overlaps(const Scene& s) {
  const auto& list = s.fill.particles;
  if (list.size() < 2) return;
  double d_min = list[0].diameter, d_max = d_min;
  for (const ParticleSpec& p : list) {
    d_min = std::min(d_min, p.diameter);
    d_max = std::max(d_max, p.diameter);
  }
  const double h = 0.5 * std::max(d_min, d_max / 32);
  const double L = s.drum.length;
  constexpr double kCellRange = 1 << 20;  // cell indices clamped to 21 bits (no overflow)
  const auto cell_of = [&](double v) {
    return static_cast<std::int64_t>(std::clamp(std::floor(v / h), -kCellRange, kCellRange));
  };
  const std::int64_t nz = s.drum.periodic ? std::max<std::int64_t>(1, cell_of(L)) : 0;
  const auto wrap_z = [&](std::int64_t k) { return nz > 0 ? ((k % nz) + nz) % nz : k; };
  const auto z_cell = [&](double z) {
    return nz > 0 ? std::min(nz - 1, cell_of(z - L * std::floor(z / L))) : cell_of(z);
  };
  // Far cells may share a key (21 bits a coordinate): they are only checked needlessly.
  const auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
    return static_cast<std::uint64_t>(x & 0x1fffff) |
           (static_cast<std::uint64_t>(y & 0x1fffff) << 21) |
           (static_cast<std::uint64_t>(z & 0x1fffff) << 42);
  };
  std::vector<std::pair<std::uint64_t, std::size_t>> by_cell(list.size());
  for (std::size_t i = 0; i < list.size(); ++i)
    by_cell[i] = {key(cell_of(list[i].r[0]), cell_of(list[i].r[1]), z_cell(list[i].r[2])), i};
  std::sort(by_cell.begin(), by_cell.end());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const ParticleSpec& a = list[i];
    const auto reach = static_cast<std::int64_t>(std::ceil(0.5 * a.diameter / h));
    const std::int64_t cx = cell_of(a.r[0]), cy = cell_of(a.r[1]), cz = z_cell(a.r[2]);
    for (std::int64_t dx = -reach; dx <= reach; ++dx)
      for (std::int64_t dy = -reach; dy <= reach; ++dy)
        for (std::int64_t dz = -reach; dz <= reach; ++dz) {
          const std::uint64_t k = key(cx + dx, cy + dy, wrap_z(cz + dz));
          auto it = std::lower_bound(by_cell.begin(), by_cell.end(),
                                     std::pair<std::uint64_t, std::size_t>{k, 0});
          for (; it != by_cell.end() && it->first == k; ++it) {
            const std::size_t j = it->second;
            const ParticleSpec& b = list[j];
            // Each pair once, from its larger grain (the later index on a tie).
            if (b.diameter > a.diameter || (b.diameter == a.diameter && j <= i)) continue;
            double ddz = a.r[2] - b.r[2];
            if (s.drum.periodic) ddz -= L * std::nearbyint(ddz / L);
            const double dist =
                std::sqrt(std::pow(a.r[0] - b.r[0], 2) + std::pow(a.r[1] - b.r[1], 2) + ddz * ddz);
            const double contact = 0.5 * (a.diameter + b.diameter);
            if (contact - dist >= kBlowUpOverlap * contact) {
              const std::size_t first = std::min(i, j), second = std::max(i, j);
              reject_key("particles[" + std::to_string(second) + "].r",
                         format_vec3(list[second].r) + " overlaps particles[" +
                             std::to_string(first) + "] at " + format_vec3(list[first].r) + " by " +
                             format_approx(100 * (contact - dist) / contact) +
                             "% of their contact diameter; allowed: less than " +
                             format_approx(100 * kBlowUpOverlap) +
                             "% (deeper is a blow-up at the first step)");
            }
          }
        }
  }
}

void validate_particles(const Scene& s) {
  const auto& list = s.fill.particles;
  if (list.size() > static_cast<std::size_t>(kMaxParticles))
    reject_key("particles", std::to_string(list.size()) + " particles; at most " +
                                std::to_string(kMaxParticles) + " allowed");
  double solid = 0;
  for (std::size_t i = 0; i < list.size(); ++i) {
    validate_particle(s, list[i], i);
    solid += std::numbers::pi / 6 * std::pow(list[i].diameter, 3);
  }
  const double capacity = kMaxPackingFraction * effective_drum_volume(s.drum);
  if (solid > capacity)
    reject_key("particles", "the particles cannot fit: their volume " + format_approx(solid) +
                                " exceeds 0.62 of the effective drum volume (" +
                                format_approx(capacity) + ")");
  validate_particle_overlaps(s);
}

void validate_pair_matrix(const std::string& prefix, const std::array<std::array<double, 2>, 2>& m,
                          Interval range) {
  check_real(prefix + "_ss", m[kSmall][kSmall], range);
  check_real(prefix + "_sb", m[kSmall][kBig], range);
  check_real(prefix + "_bb", m[kBig][kBig], range);
  // The file has one sb key; a non-symmetric matrix could not be written or meant.
  if (m[kSmall][kBig] != m[kBig][kSmall])
    reject(prefix + "_sb", format_number(m[kSmall][kBig]),
           "must equal the big-small value " + format_number(m[kBig][kSmall]) +
               " (the matrix is symmetric)");
}

void validate_forces(const ForceParams& f) {
  check_real("forces.k_n", f.k_n, kPositive);
  check_real("forces.gamma_n", f.gamma_n, kNonNegative);
  check_real("forces.k_g", f.k_g, kNonNegative);
  check_real("forces.k_g_wall", f.k_g_wall, kNonNegative);
  check_real("forces.u_reset", f.u_reset, kPositive);
  validate_pair_matrix("forces.gamma_s", f.gamma_s, kNonNegative);
  validate_pair_matrix("forces.mu", f.mu, kFrictionRange);
  check_real("forces.gamma_s_wall_small", f.gamma_s_wall[kSmall], kNonNegative);
  check_real("forces.gamma_s_wall_big", f.gamma_s_wall[kBig], kNonNegative);
  check_real("forces.mu_wall_small", f.mu_wall[kSmall], kFrictionRange);
  check_real("forces.mu_wall_big", f.mu_wall[kBig], kFrictionRange);
}

// A bound printed to 6 significant digits, rounded the safe way (up for a least value, down
// for a most), so that the value printed is itself allowed.
std::string format_bound(double v, bool up) {
  const double unit = std::pow(10.0, std::floor(std::log10(std::abs(v))) - 5);
  return format_approx((up ? std::ceil(v / unit) : std::floor(v / unit)) * unit);
}

// The step count 2 pi n_R / (|Omega| dt) must fit the int64 step counter with room to spare.
// A plausible run length with a vanishing Omega is Omega's fault; otherwise the length's.
void validate_step_count(const Scene& s) {
  constexpr double kMaxSteps = 4e18;
  constexpr double kPlausibleRevolutions = 1e6;
  const double per_revolution = 2 * std::numbers::pi / (std::abs(s.drum.omega) * s.dt);
  if (s.revolutions * per_revolution < kMaxSteps) return;
  const std::string at = " steps at dt = " + format_number(s.dt);
  if (s.revolutions <= kPlausibleRevolutions)
    reject("drum.omega", format_number(s.drum.omega),
           "one revolution would take " + format_approx(per_revolution) + at +
               " and the run more than 4e18 in all; allowed: |omega| above " +
               format_bound(2 * std::numbers::pi * s.revolutions / (kMaxSteps * s.dt), true) +
               " for revolutions = " + format_number(s.revolutions));
  reject("revolutions", format_number(s.revolutions),
         "the run would take " + format_approx(s.revolutions * per_revolution) + at +
             ", more than 4e18; allowed range (0, " +
             format_bound(kMaxSteps / per_revolution, false) + ") at this omega and dt");
}

void validate_output(const Scene& s) {
  const OutputParams& o = s.output;
  check_real("output.sample_interval", o.sample_interval, kPositive);
  check_real("output.axial_bin", o.axial_bin,
             {s.drum.length / kMaxProfileBins, s.drum.length, false, false},
             "at most L, and at least L / 100000: no more than 100000 slices");
  check_real("output.radial_bin", o.radial_bin,
             {s.drum.diameter / kMaxProfileBins, s.drum.diameter / 2, false, false},
             "at most D/2, and at least D / 100000: no more than 100000 bins");
  // The counts as the profiles make them (round(L / w) slices, ceil(D / bin) bins): at the
  // bound itself rounding can give one more.
  if (axial_slice_count(s.drum.length, o.axial_bin) > kMaxProfileBins)
    reject("output.axial_bin", format_number(o.axial_bin),
           "gives more than 100000 axial slices; allowed range (" +
               format_number(s.drum.length / kMaxProfileBins) + ", " +
               format_number(s.drum.length) +
               "] (L / 100000 up to L: at L / 100000 itself rounding gives one slice more)");
  if (std::ceil(s.drum.diameter / o.radial_bin) > kMaxProfileBins)
    reject("output.radial_bin", format_number(o.radial_bin),
           "gives more than 100000 radial bins; allowed range (" +
               format_number(s.drum.diameter / kMaxProfileBins) + ", " +
               format_number(s.drum.diameter / 2) +
               "] (D / 100000 up to D / 2: at D / 100000 itself rounding gives one bin more)");
  check_real("output.checkpoint_interval", o.checkpoint_interval, kPositive);
  check_int("output.checkpoints_kept", o.checkpoints_kept, 1, kMaxCheckpointsKept);
  check_int("output.snapshot_every", o.snapshot_every, 0, INT_MAX, "0: no snapshots");
  reject_control_characters("output.author", o.author);
  // HDF5 keeps the attribute in the object header, which holds 64 KiB; a name is far shorter.
  if (o.author.size() > kMaxAuthorBytes)
    reject("output.author", quote(o.author.substr(0, 40)) + "...",
           "is " + std::to_string(o.author.size()) + " bytes long; allowed: at most " +
               std::to_string(kMaxAuthorBytes));
}

}  // namespace

void validate_scene(const Scene& s) {
  validate_run(s);
  // b and skin first: the drum bounds depend on them.
  check_real("fill.b", s.fill.b, {0, 4, true, false});
  check_real("neighbour.skin", s.neighbour.skin, {0.05, 2, true, false});
  validate_drum(s);
  validate_step_count(s);
  validate_fill(s);
  validate_particles(s);
  validate_forces(s.force);
  validate_output(s);
}

}  // namespace grancyl
