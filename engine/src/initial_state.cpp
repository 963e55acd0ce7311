#include "initial_state.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "grancyl/fill.hpp"
#include "rng.hpp"

namespace grancyl::detail {

namespace {

constexpr double kGap = 0.05;  // clearance between grains and walls at t = 0

// FCC lattice as the even-parity subset of a simple cubic grid of spacing h = a / sqrt(2),
// so nearest neighbours (distance a) are the 12 offsets (+-1, +-1, 0) and permutations.
struct Lattice {
  double h = 0;
  int i0 = 0, j0 = 0, k0 = 0, ni = 0, nj = 0, nk = 0;
  std::vector<std::array<double, 3>> pos;
  std::vector<std::array<int, 3>> cell;
  std::vector<int> index;  // dense (i, j, k) -> site, -1 if none

  int at(int i, int j, int k) const {
    if (i < 0 || j < 0 || k < 0 || i >= ni || j >= nj || k >= nk) return -1;
    return index[(static_cast<std::size_t>(k) * nj + j) * ni + i];
  }
};

// How far inside the wall surface (radius R) a grain of present diameter d must start: the
// image wall touches at d, a lattice of fixed grains (drum.wall = "grains", full size d_w)
// at (d + d_w) / 2, which is the larger while a dense start's grains are small or d_w > d.
double wall_clearance(const DrumParams& drum, double d) {
  return drum.wall == WallKind::kGrains ? std::max(d, 0.5 * (d + drum.wall_grain_diameter)) : d;
}

// Sites where a grain of diameter `d_max` fits (clear of the wall and, capped, of the caps).
Lattice build_lattice(const DrumParams& drum, double a, double d_max) {
  Lattice lat;
  lat.h = a / std::sqrt(2.0);
  const double R = 0.5 * drum.diameter;
  const double rmax = R - wall_clearance(drum, d_max) - kGap;
  const double zlo = drum.periodic ? 0.0 : d_max + kGap;
  const double zhi = drum.periodic ? drum.length - a : drum.length - d_max - kGap;
  lat.i0 = static_cast<int>(std::floor(-R / lat.h));
  lat.j0 = lat.i0;
  lat.k0 = 0;
  lat.ni = lat.nj = static_cast<int>(std::ceil(2 * R / lat.h)) + 2;
  lat.nk = static_cast<int>(std::ceil(drum.length / lat.h)) + 2;
  lat.index.assign(static_cast<std::size_t>(lat.ni) * lat.nj * lat.nk, -1);
  for (int k = 0; k < lat.nk; ++k)
    for (int j = 0; j < lat.nj; ++j)
      for (int i = 0; i < lat.ni; ++i) {
        if (((i + lat.i0) + (j + lat.j0) + k) % 2 != 0) continue;
        const double x = (i + lat.i0) * lat.h, y = (j + lat.j0) * lat.h, z = k * lat.h;
        if (x * x + y * y >= rmax * rmax || z < zlo || z > zhi) continue;
        lat.index[(static_cast<std::size_t>(k) * lat.nj + j) * lat.ni + i] =
            static_cast<int>(lat.pos.size());
        lat.pos.push_back({x, y, z});
        lat.cell.push_back({i, j, k});
      }
  return lat;
}

bool has_big_neighbour(const Lattice& lat, int s, const std::vector<char>& big) {
  static constexpr int kOff[12][3] = {{1, 1, 0}, {1, -1, 0}, {-1, 1, 0}, {-1, -1, 0},
                                      {1, 0, 1}, {1, 0, -1}, {-1, 0, 1}, {-1, 0, -1},
                                      {0, 1, 1}, {0, 1, -1}, {0, -1, 1}, {0, -1, -1}};
  const auto& c = lat.cell[s];
  for (const auto& o : kOff) {
    const int t = lat.at(c[0] + o[0], c[1] + o[1], c[2] + o[2]);
    if (t >= 0 && big[t]) return true;
  }
  return false;
}

bool big_fits(const DrumParams& drum, const std::array<double, 3>& p, double d_big, double a) {
  const double R = 0.5 * drum.diameter;
  const double rmax = R - wall_clearance(drum, d_big) - kGap;
  if (p[0] * p[0] + p[1] * p[1] >= rmax * rmax) return false;
  // Periodic: the big grains of the lowest layer (z = 0) have images at z = L, so a big grain
  // must keep d_big from there too; inside, the sublattice keeps bigs sqrt(2) a >= d_big apart.
  if (drum.periodic) return p[2] <= drum.length - d_big - kGap;
  return p[2] >= d_big + kGap && p[2] <= drum.length - d_big - kGap && a > 0;
}

// Site order from the bottom up, ties broken randomly so layers are not filled in x order.
std::vector<int> bottom_up_order(const Lattice& lat, Rng& rng) {
  std::vector<double> key(lat.pos.size());
  for (std::size_t s = 0; s < key.size(); ++s)
    key[s] = lat.pos[s][1] + 1e-3 * lat.h * rng.uniform();
  std::vector<int> order(lat.pos.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[a] < key[b]; });
  return order;
}

template <class T>
void shuffle(std::vector<T>& v, Rng& rng) {
  for (std::size_t k = v.size(); k > 1; --k) std::swap(v[k - 1], v[rng.below(k)]);
}

// A loose lattice collapses when the run starts: a grain placed a height h above the settled
// bed falls freely and meets the grains there at v = sqrt(2 g h). Two grains of diameter d
// (m = d^3) meeting at v compress by at most v sqrt(m_red / k_n), m_red = d^3 / 2 (Eq. 1
// without damping), i.e. by v sqrt(d / (2 k_n)) of their diameter. Starts whose highest grain
// would hit the bed harder than kMaxStartImpact are placed on a denser lattice at reduced size
// and grow, the path a fill too dense for full-size grains takes anyway. Table I's run V
// (D = 40, rho = 0.18: its lattice, spaced for big-small neighbours, stands 18.7 above the
// settled bed) is estimated at 0.44 and blew up at a compression of 0.47 (the limit is 0.5);
// the other Table I starts are at 0.21-0.37, run, and stay as they were.
constexpr double kGrowStep = 0.97;       // the lattice scale is tried at 1, 0.97, 0.97^2, ...
constexpr double kMinGrow = 0.35;        // ... down to this
constexpr double kMaxStartImpact = 0.4;  // estimated impact compression / diameter
constexpr double kSettledPacking = 0.6;  // volume fraction of the settled bed (estimate)

// Height (y) of the free surface of a settled bed of the given grain volume: a circular
// segment of the cross-section (radius R - d_s / 2, where grain surfaces stop) along the drum.
double settled_surface(const DrumParams& drum, double grain_volume) {
  const double R = 0.5 * drum.diameter - 0.5 * kSmallDiameter;
  const double area = grain_volume / (kSettledPacking * drum.length);
  double lo = 0, hi = 2 * R;
  for (int it = 0; it < 60; ++it) {
    const double h = 0.5 * (lo + hi), c = R - h;
    const double segment = R * R * std::acos(std::clamp(c / R, -1.0, 1.0)) -
                           c * std::sqrt(std::max(0.0, R * R - c * c));
    (segment < area ? lo : hi) = h;
  }
  return -R + 0.5 * (lo + hi);
}

// Estimated compression / diameter when the highest placed grain lands on the settled bed.
double start_impact(const Scene& scene, const Lattice& lat, const std::vector<char>& used,
                    std::int64_t n, std::int64_t n_big) {
  // The grains' volume at their mean diameters (the nominal volume is at d_s).
  const double b = scene.fill.b;
  const double volume = static_cast<double>(n) * nominal_mean_volume(scene.fill) *
                        std::pow((kSmallDiameter - 0.5 * kDiameterSpread) / kSmallDiameter, 3);
  double top = -0.5 * scene.drum.diameter;
  for (std::size_t s = 0; s < lat.pos.size(); ++s)
    if (used[s]) top = std::max(top, lat.pos[s][1]);
  const double fall = std::max(0.0, top - settled_surface(scene.drum, volume));
  const double d = (n_big > 0 ? b : 1.0) * kSmallDiameter;
  return std::sqrt(2 * std::max(0.0, scene.gravity) * fall) * std::sqrt(d / (2 * scene.force.k_n));
}

// Chooses big and small sites; returns false if this lattice is too small.
bool assign_sites(const Scene& scene, const Lattice& lat, double d_big, double a,
                  std::int64_t n_big, std::int64_t n_small, Rng& rng, std::vector<char>& big,
                  std::vector<char>& used) {
  const auto order = bottom_up_order(lat, rng);
  const std::size_t n_sites = order.size();
  const std::size_t n = static_cast<std::size_t>(n_big + n_small);
  if (n_sites < n) return false;
  big.assign(n_sites, 0);
  used.assign(n_sites, 0);
  const bool preseg = scene.fill.initial == grancyl::InitialState::kPresegregated;
  // Alternating blocks, each as long as its share of its species' volume (a level bed).
  // Equal lengths once put all the big grains of an odd count into fewer blocks, a bed
  // twice as deep there.
  const int blocks = static_cast<int>(scene.fill.blocks);  // validated: at most L / d_max
  const int big_blocks = std::max(1, blocks) / 2;
  const auto [small_len, big_len] =
      presegregated_block_lengths(scene.fill, scene.drum.length, blocks);
  auto block_is_big = [&](int s) {
    // Block pairs (small, big) of length small_len + big_len from z = 0.
    const double z = lat.pos[s][2], pair = small_len + big_len;
    const double in_pair = z - std::floor(z / pair) * pair;
    return big_blocks > 0 && z < big_blocks * pair && in_pair >= small_len;
  };
  if (preseg) {
    std::int64_t placed_big = 0, placed_small = 0;
    for (int s : order) {
      if (block_is_big(s)) {
        if (placed_big < n_big && big_fits(scene.drum, lat.pos[s], d_big, a) &&
            !has_big_neighbour(lat, s, big)) {
          big[s] = used[s] = 1;
          ++placed_big;
        }
      } else if (placed_small < n_small) {
        used[s] = 1;
        ++placed_small;
      }
    }
    return placed_big == n_big && placed_small == n_small;
  }
  // Mixed: bigs at random among the sites of one simple-cubic sublattice (all three cell
  // indices even: no two such sites are FCC neighbours) within the lowest M sites, smalls at
  // random among the other sites there; M grows until both fit. Drawing bigs from a fixed
  // sublattice (a quarter of the sites) instead of excluding neighbours of random picks avoids
  // jamming, so even b = 1.3 at equal volumes (31 % bigs by number) starts mixed throughout the
  // bed.
  auto on_sublattice = [&](int s) {
    const auto& c = lat.cell[s];
    return ((c[0] + lat.i0) % 2 == 0) && ((c[1] + lat.j0) % 2 == 0) && (c[2] % 2 == 0);
  };
  std::size_t m = n;
  for (int attempt = 0; attempt < 200 && m <= n_sites; ++attempt) {
    std::vector<int> cand;
    for (std::size_t q = 0; q < m; ++q) {
      const int s = order[q];
      if (on_sublattice(s) && big_fits(scene.drum, lat.pos[s], d_big, a)) cand.push_back(s);
    }
    const std::int64_t free_small = static_cast<std::int64_t>(m) - n_big;
    if (static_cast<std::int64_t>(cand.size()) >= n_big && free_small >= n_small) {
      shuffle(cand, rng);
      std::fill(big.begin(), big.end(), 0);
      for (std::int64_t k = 0; k < n_big; ++k) big[cand[static_cast<std::size_t>(k)]] = 1;
      // Smalls at random among the other sites of the region, so that any sites left empty
      // (when M had to exceed N) are spread through the bed, not stacked on top.
      std::vector<int> rest;
      for (std::size_t q = 0; q < m; ++q)
        if (!big[order[q]]) rest.push_back(order[q]);
      shuffle(rest, rng);
      for (std::size_t q = 0; q < m; ++q) used[order[q]] = big[order[q]];
      for (std::int64_t k = 0; k < n_small; ++k) used[rest[static_cast<std::size_t>(k)]] = 1;
      return true;
    }
    if (m == n_sites) break;
    const std::size_t shortfall = static_cast<std::size_t>(
        std::max<std::int64_t>(n_big - static_cast<std::int64_t>(cand.size()), 0));
    m = std::min(n_sites, m + 4 * shortfall + n / 100 + 1);
  }
  return false;
}

}  // namespace

LatticeState make_lattice_state(const Scene& scene) {
  const std::int64_t n = resolved_particle_count(scene);
  if (n <= 0) throw std::invalid_argument("fill: no particles to place (set fill.n or fill.rho)");
  const double f_big = big_number_fraction(scene.fill);
  const std::int64_t n_big = std::llround(f_big * static_cast<double>(n));
  const std::int64_t n_small = n - n_big;
  const double b = scene.fill.b;
  const double ds = kSmallDiameter;
  // Lattice spacing at which no two grains overlap: small-small, big-small neighbours,
  // and big-big second neighbours (bigs are never nearest neighbours).
  double a_req = ds;
  if (n_big > 0) a_req = std::max({ds, 0.5 * (1.0 + b) * ds, b * ds / std::sqrt(2.0)});
  a_req += kGap;

  Rng rng(scene.fill.seed);
  std::vector<char> big, used;
  for (double grow = 1.0; grow > kMinGrow; grow *= kGrowStep) {
    const double a = a_req * grow;
    const double d_big = (n_big > 0 ? b : 1.0) * ds * grow;
    const Lattice lat = build_lattice(scene.drum, a, ds * grow);
    if (!assign_sites(scene, lat, d_big, a, n_big, n_small, rng, big, used)) continue;
    // (The smallest scale is taken whatever the estimate says.)
    if (grow * kGrowStep > kMinGrow && start_impact(scene, lat, used, n, n_big) > kMaxStartImpact)
      continue;
    LatticeState out;
    out.grow = grow;
    out.particles.reserve(static_cast<std::size_t>(n));
    for (std::size_t s = 0; s < lat.pos.size(); ++s) {
      if (!used[s]) continue;
      ParticleSpec p;
      p.r = lat.pos[s];
      p.species = big[s] ? kBig : kSmall;
      const double scale = big[s] ? b : 1.0;
      p.diameter = scale * rng.uniform(ds - kDiameterSpread, ds);
      // Small random velocity of fixed magnitude in a random direction.
      double vx = rng.normal(), vy = rng.normal(), vz = rng.normal();
      const double norm = std::sqrt(vx * vx + vy * vy + vz * vz);
      const double s_v = norm > 0 ? scene.fill.initial_speed / norm : 0.0;
      p.v = {vx * s_v, vy * s_v, vz * s_v};
      out.particles.push_back(p);
    }
    return out;
  }
  throw std::invalid_argument("fill: " + std::to_string(n) +
                              " particles do not fit on a lattice in this drum; lower fill.n "
                              "or fill.rho");
}

}  // namespace grancyl::detail
