#include "grancyl/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <sstream>
#include <unordered_map>

#include "contact_law.hpp"
#include "grancyl/scene_warnings.hpp"
#include "initial_state.hpp"
#include "lattice_slips.hpp"
#include "neighbour_list.hpp"
#include "pair_kernel.hpp"
#include "wall_lattice.hpp"

namespace grancyl {

using detail::ContactCoefficients;
using detail::Vec3;

namespace {

// Grains placed at reduced size grow by (1 / kGrowTime) of full size per time unit.
constexpr double kGrowTime = 5.0;  // MD time units

// Which optional parts the force kernel evaluates; fixed for a run.
struct KernelFeatures {
  bool friction;  // f_s (Eq. 3) at pairs or wall
  bool history;   // f_g: per-pair accumulated slip
  bool table;     // species-dependent gamma_s / mu
  bool periodic;  // minimum image along the axis, no end caps
};

// Leapfrog half kick of translation and rotation; gravity g acts along -y.
inline void half_kick(Particles& p, std::size_t i, double h, double g) {
  const double im = p.inv_mass[i], ii = p.inv_inertia[i];
  p.vx[i] += h * p.fx[i] * im;
  p.vy[i] += h * (p.fy[i] * im - g);
  p.vz[i] += h * p.fz[i] * im;
  p.wx[i] += h * p.tx[i] * ii;
  p.wy[i] += h * p.ty[i] * ii;
  p.wz[i] += h * p.tz[i] * ii;
}

}  // namespace

struct Simulation::Impl {
  Scene scene;
  Particles p;
  detail::NeighbourList nl;
  int threads = 1;

  // Per-pair storage, indexed like nl.partner.
  std::vector<double> hux, huy, huz;  // u_ij (oriented owner - partner)
  std::vector<double> pfx, pfy, pfz;  // force on the owner
  std::vector<double> pwx, pwy, pwz;  // r_ij x f_t / (d_i + d_j); torques -d_i w, -d_j w
  // Previous list, kept to carry the history across a rebuild.
  std::vector<std::uint32_t> old_start, old_partner;
  std::vector<double> old_hux, old_huy, old_huz;

  std::vector<double> ref_x, ref_y, ref_z;                        // positions at the last rebuild
  std::vector<std::uint32_t> wall_list, cap_list;                 // boundary candidates
  std::vector<std::vector<std::uint32_t>> wall_parts, cap_parts;  // per thread, while listing
  std::vector<std::uint32_t> perm, inv_perm, scratch_u32;
  std::vector<double> top_disp;  // per thread: the two largest squared displacements
  std::vector<double> scratch;

  std::int64_t step = 0;
  double time = 0, omega = 0, phase = 0;
  double wall_angle = 0;  // the wall's azimuth, integral of Omega dt (where its grains are)
  double grow = 1.0;      // diameter scale of the initial growth stage
  std::int64_t rebuilds = 0;
  bool need_rebuild = true;

  KernelFeatures features{};
  bool wall_history = false;         // the wall's spring (k_g_wall), independent of the pairs' k_g
  detail::PairKernel pair_kernel;    // instantiation for this scene's features
  std::vector<double> rec_store;     // packed per-grain records, when pair_kernel.packed
  double* rec = nullptr;             // rec_store's first 64-byte boundary
  bool records_current = false;      // rec holds this step's x, v, w (packed by kick_drift)
  bool pack_while_kicking = false;   // pack in kick_drift rather than in a pass of its own
  std::vector<std::uint32_t> owner;  // owner i of each pair (flat pair loop)
  std::vector<std::int32_t> species32;  // c_i widened, refreshed at every rebuild
  ContactCoefficients pair_coef[2][2];
  ContactCoefficients wall_coef[2];
  double cap_k_n = 0, cap_gamma_n = 0;
  double R = 0, L = 0, dt = 0, g = 0;
  bool grain_wall = false;       // drum.wall = "grains"
  detail::WallLattice lattice;   // its grains, when grain_wall
  bool lattice_history = false;  // grain_wall with the wall's spring: slips per contact
  detail::LatticeSlips lattice_slips;
  std::int64_t lattice_overflows = 0;  // contacts beyond the slots (no f_g there)
  std::int64_t lattice_backstops = 0;  // full-size grains that reached the lattice's backstop

  // Largest centre distance at which grain i (diameter d) can touch the curved wall.
  double wall_reach(double d) const { return grain_wall ? 0.5 * (d + lattice.d_w) : d; }

  void configure(const Scene& s);
  void set_particles(std::vector<ParticleSpec> specs);
  void choose_packing();
  void rebuild(bool keep_forces = false);  // keep_forces: f, tau stay valid (a restart)
  void build_lists_from(const std::vector<double>& rx, const std::vector<double>& ry,
                        const std::vector<double>& rz);
  void transfer_history();
  void resize_pair_buffers();
  void kick_drift();
  void kick();
  void compute_forces();
  void pair_forces();
  void reserve_records();
  void pack_records();
  // Grain i's kernel inputs: x y z d | vx vy vz c | wx wy wz 0 (pair_kernel.hpp).
  void pack_record(std::size_t i) {
    double* __restrict g = rec + detail::kRecordDoubles * i;
    g[0] = p.x[i];
    g[1] = p.y[i];
    g[2] = p.z[i];
    g[3] = p.diameter[i];
    g[4] = p.vx[i];
    g[5] = p.vy[i];
    g[6] = p.vz[i];
    g[7] = static_cast<double>(species32[i]);
    g[8] = p.wx[i];
    g[9] = p.wy[i];
    g[10] = p.wz[i];
    g[11] = 0.0;
  }
  template <bool kF, bool kH>
  void wall_forces();
  template <bool kF, bool kH>
  void grain_wall_forces();
  double grain_wall_overlap(std::size_t i) const;  // deepest overlap / contact distance
  void cap_forces();
  void gather_partner_forces();
  [[noreturn]] void report_blow_up();
  void check_contained();
  void do_step();
};

void Simulation::Impl::configure(const Scene& s) {
  scene = s;
  R = 0.5 * s.drum.diameter;
  L = s.drum.length;
  dt = s.dt;
  g = s.gravity;
  omega = s.drum.omega;
  grain_wall = s.drum.wall == WallKind::kGrains;
  if (grain_wall)
    lattice = detail::WallLattice::make(R, L, s.drum.wall_grain_diameter, s.drum.periodic);
  threads = s.threads > 0 ? s.threads : omp_get_max_threads();
  const auto& f = s.force;
  const double gamma_n = f.normal_damping ? f.gamma_n : 0.0;
  const bool spring = f.tangential_spring && f.k_g > 0.0;
  for (int a = 0; a < 2; ++a) {
    for (int c = 0; c < 2; ++c) {
      auto& k = pair_coef[a][c];
      k.k_n = f.k_n;
      k.gamma_n = gamma_n;
      k.gamma_s = f.sliding_friction ? f.gamma_s[a][c] : 0.0;
      k.mu = f.mu[a][c];
      k.k_g = spring ? f.k_g : 0.0;
      k.u_reset = f.u_reset;
    }
    auto& w = wall_coef[a];
    w.k_n = f.k_n;
    w.gamma_n = gamma_n;
    w.gamma_s = (f.sliding_friction && f.wall_friction) ? f.gamma_s_wall[a] : 0.0;
    w.mu = f.wall_friction ? f.mu_wall[a] : 0.0;
    // The wall's spring is its own setting: k_g_wall > 0 works even when k_g = 0.
    w.k_g = (f.tangential_spring && f.wall_friction && f.k_g_wall > 0) ? f.k_g_wall : 0.0;
    w.u_reset = f.u_reset;
  }
  cap_k_n = f.k_n;
  cap_gamma_n = gamma_n;
  features.friction = f.sliding_friction;
  features.history = spring;
  wall_history = wall_coef[0].k_g > 0 || wall_coef[1].k_g > 0;
  lattice_history = grain_wall && wall_history;
  const auto& gs = f.gamma_s;
  const auto& mu = f.mu;
  features.table = !(gs[0][0] == gs[0][1] && gs[0][0] == gs[1][1] && mu[0][0] == mu[0][1] &&
                     mu[0][0] == mu[1][1]);
  features.periodic = s.drum.periodic;
  pair_kernel =
      detail::select_pair_kernel((features.friction ? 8 : 0) | (features.history ? 4 : 0) |
                                 (features.table ? 2 : 0) | (features.periodic ? 1 : 0));
}

void Simulation::Impl::choose_packing() {
  // Beyond the caches (some 1 KiB per grain), packing the records during the first half kick
  // saves a sweep through memory (3 % at 250k grains); below, the separate pass is a little
  // faster (1-2 % on run E). Same bits either way; GRANCYL_PACK_WHILE_KICKING=0/1 overrides.
  constexpr std::size_t kPackWhileKicking = 100000;
  const char* env = std::getenv("GRANCYL_PACK_WHILE_KICKING");
  pack_while_kicking = env && *env ? env[0] == '1' : p.size() >= kPackWhileKicking;
}

void Simulation::Impl::set_particles(std::vector<ParticleSpec> specs) {
  p = Particles{};
  for (std::size_t k = 0; k < specs.size(); ++k)
    p.push_back(specs[k], static_cast<std::uint32_t>(k));
}

void Simulation::Impl::resize_pair_buffers() {
  const std::size_t np = nl.pairs();
  if (owner.capacity() < np) owner.reserve(detail::with_headroom(np));
  owner.resize(np);
  const std::size_t n = p.size();
  species32.resize(n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) {
    species32[i] = p.species[i];
    for (std::uint32_t q = nl.start[i]; q < nl.start[i + 1]; ++q)
      owner[q] = static_cast<std::uint32_t>(i);
  }
  for (auto* v : {&pfx, &pfy, &pfz, &pwx, &pwy, &pwz}) {
    if (v->capacity() < np) v->reserve(detail::with_headroom(np));
    v->resize(np);
  }
  if (features.history)
    for (auto* v : {&hux, &huy, &huz}) {
      if (v->capacity() < np) v->reserve(detail::with_headroom(np));
      v->resize(np);
    }
}

void Simulation::Impl::build_lists_from(const std::vector<double>& rx,
                                        const std::vector<double>& ry,
                                        const std::vector<double>& rz) {
  // The list uses full-size cutoffs even while grains grow, so no contact can be missed.
  nl.build(rx.data(), ry.data(), rz.data(), p.diameter.data(), p.size(), 1.0, threads);
  // Boundary candidates: a grain can move up to a whole skin before the next rebuild. Each
  // thread lists its own block of grains; the blocks are joined in order.
  const std::size_t n = p.size();
  const double margin = nl.skin;
  if (static_cast<int>(wall_parts.size()) < threads)
    wall_parts.resize(threads), cap_parts.resize(threads);
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    auto& wall = wall_parts[t];
    auto& cap = cap_parts[t];
    wall.clear();
    cap.clear();
    // Room for the whole block at once: a bed that shifts towards the wall must not make a
    // later rebuild allocate (no allocation in the step loop).
    const std::size_t begin = n * t / nt, end = n * (t + 1) / nt;
    if (wall.capacity() < end - begin) wall.reserve(end - begin);
    if (cap.capacity() < end - begin) cap.reserve(end - begin);
    for (std::size_t i = begin; i < end; ++i) {
      const double reach = wall_reach(p.diameter[i]) + margin;
      const double rho = std::sqrt(rx[i] * rx[i] + ry[i] * ry[i]);
      if (R - rho < reach) {
        wall.push_back(static_cast<std::uint32_t>(i));
      } else {
        p.uwx[i] = p.uwy[i] = p.uwz[i] = 0.0;
        if (lattice_history) lattice_slips.clear(i);
      }
      // The caps are smooth whatever the curved wall is: contact below d_i (cap_forces).
      const double cap_reach = p.diameter[i] + margin;
      if (!features.periodic && (rz[i] < cap_reach || rz[i] > L - cap_reach))
        cap.push_back(static_cast<std::uint32_t>(i));
    }
  }
  wall_list.clear();
  cap_list.clear();
  if (wall_list.capacity() < n) wall_list.reserve(n);
  if (cap_list.capacity() < n) cap_list.reserve(n);
  for (int t = 0; t < threads; ++t) {
    wall_list.insert(wall_list.end(), wall_parts[t].begin(), wall_parts[t].end());
    cap_list.insert(cap_list.end(), cap_parts[t].begin(), cap_parts[t].end());
  }
}

void Simulation::Impl::check_contained() {
  const std::size_t n = p.size();
  // First offender by index (a min-reduction keeps the report independent of threads).
  std::size_t bad = n;
#pragma omp parallel for schedule(static) num_threads(threads) reduction(min : bad)
  for (std::size_t i = 0; i < n; ++i) {
    const double rho2 = p.x[i] * p.x[i] + p.y[i] * p.y[i];
    const bool bad_z = !features.periodic && !(p.z[i] >= 0.0 && p.z[i] <= L);
    if (!(rho2 <= R * R) || bad_z || !std::isfinite(p.z[i])) bad = std::min(bad, i);
  }
  if (bad == n) return;
  const std::size_t i = bad;
  std::ostringstream msg;
  msg << "particle " << p.id[i] << " left the drum at step " << step << " (r = (" << p.x[i] << ", "
      << p.y[i] << ", " << p.z[i] << ")); dt = " << dt
      << " is probably too large for k_n = " << scene.force.k_n;
  throw SimulationError(msg.str(), step, p.id[i], NAN);
}

void Simulation::Impl::rebuild(bool keep_forces) {
  check_contained();
  const std::size_t n = p.size();
  if (features.periodic)
    for (std::size_t i = 0; i < n; ++i) p.z[i] -= L * std::floor(p.z[i] / L);
  nl.sort_order(p, perm, threads);
  // Forces are recomputed right after a rebuild, except in a restart that keeps the saved ones.
  p.permute(perm, scratch, scratch_u32, threads, keep_forces);
  if (lattice_history) {
    if (lattice_slips.grains() != n)
      lattice_slips.resize(n);
    else
      lattice_slips.permute(perm);
  }
  records_current = false;
  if (features.history) {
    old_start.swap(nl.start);
    old_partner.swap(nl.partner);
    old_hux.swap(hux);
    old_huy.swap(huy);
    old_huz.swap(huz);
  }
  ref_x.resize(n);
  ref_y.resize(n);
  ref_z.resize(n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) {
    ref_x[i] = p.x[i];
    ref_y[i] = p.y[i];
    ref_z[i] = p.z[i];
  }
  build_lists_from(ref_x, ref_y, ref_z);
  resize_pair_buffers();
  if (features.history) transfer_history();
  ++rebuilds;
  need_rebuild = false;
}

void Simulation::Impl::transfer_history() {
  // New pair (i, j) had old indices (perm[i], perm[j]); find it in either old owner's list.
  const std::size_t n = p.size();
  const bool have_old = old_start.size() == n + 1;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t io = perm[i];
    for (std::uint32_t q = nl.start[i]; q < nl.start[i + 1]; ++q) {
      double ux = 0, uy = 0, uz = 0;
      if (have_old) {
        const std::uint32_t jo = perm[nl.partner[q]];
        bool found = false;
        for (std::uint32_t k = old_start[io]; k < old_start[io + 1]; ++k)
          if (old_partner[k] == jo) {
            ux = old_hux[k];
            uy = old_huy[k];
            uz = old_huz[k];
            found = true;
            break;
          }
        if (!found)
          for (std::uint32_t k = old_start[jo]; k < old_start[jo + 1]; ++k)
            if (old_partner[k] == io) {
              ux = -old_hux[k];
              uy = -old_huy[k];
              uz = -old_huz[k];
              break;
            }
      }
      hux[q] = ux;
      huy[q] = uy;
      huz[q] = uz;
    }
  }
}

void Simulation::Impl::kick_drift() {
  const std::size_t n = p.size();
  const double h = 0.5 * dt;
  // The two largest displacements since the last rebuild: a pair can have closed in by at
  // most their sum, so the list stays valid while d1 + d2 < skin (rarer rebuilds than
  // 2 d1 < skin when a few grains fly fast).
  if (static_cast<int>(top_disp.size()) < 2 * threads) top_disp.resize(2 * threads);
  std::fill(top_disp.begin(), top_disp.end(), 0.0);
  const bool pack = pair_kernel.packed && pack_while_kicking;
  if (pack) reserve_records();
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    double m1 = 0.0, m2 = 0.0;
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < n; ++i) {
      half_kick(p, i, h, g);
      p.x[i] += dt * p.vx[i];
      p.y[i] += dt * p.vy[i];
      p.z[i] += dt * p.vz[i];
      if (pack) pack_record(i);  // a rebuild re-packs in the new order
      const double dx = p.x[i] - ref_x[i], dy = p.y[i] - ref_y[i], dz = p.z[i] - ref_z[i];
      double d2 = dx * dx + dy * dy + dz * dz;
      if (!(d2 == d2)) d2 = INFINITY;  // NaN: force a rebuild, which reports it
      if (d2 > m1) {
        m2 = m1;
        m1 = d2;
      } else if (d2 > m2)
        m2 = d2;
    }
    top_disp[2 * t] = m1;
    top_disp[2 * t + 1] = m2;
  }
  double m1 = 0.0, m2 = 0.0;
  for (std::size_t t = 0; 2 * t < top_disp.size(); ++t)
    for (double d2 : {top_disp[2 * t], top_disp[2 * t + 1]}) {
      if (d2 > m1) {
        m2 = m1;
        m1 = d2;
      } else if (d2 > m2)
        m2 = d2;
    }
  if (std::sqrt(m1) + std::sqrt(m2) >= nl.skin) need_rebuild = true;
  records_current = pack;
}

void Simulation::Impl::kick() {
  const std::size_t n = p.size();
  const double h = 0.5 * dt;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) {
    half_kick(p, i, h, g);
  }
}

void Simulation::Impl::reserve_records() {
  // The kernel loads each grain's inputs as three aligned 32-byte quarters (pair_kernel.hpp).
  const std::size_t need = detail::kRecordDoubles * p.size() + 8;
  if (rec_store.size() >= need) return;
  rec_store.assign(need, 0.0);
  const auto addr = reinterpret_cast<std::uintptr_t>(rec_store.data());
  rec = rec_store.data() + ((64 - addr % 64) % 64) / sizeof(double);
}

void Simulation::Impl::pack_records() {
  reserve_records();
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) pack_record(i);
  records_current = true;
}

void Simulation::Impl::pair_forces() {
  if (pair_kernel.packed && !records_current) pack_records();
  records_current = false;  // the closing kick changes v and w
  detail::PairKernelArgs a{};
  a.rec = pair_kernel.packed ? rec : nullptr;
  a.x = p.x.data();
  a.y = p.y.data();
  a.z = p.z.data();
  a.vx = p.vx.data();
  a.vy = p.vy.data();
  a.vz = p.vz.data();
  a.wx = p.wx.data();
  a.wy = p.wy.data();
  a.wz = p.wz.data();
  a.d = p.diameter.data();
  a.species = species32.data();
  a.owner = owner.data();
  a.partner = nl.partner.data();
  a.pfx = pfx.data();
  a.pfy = pfy.data();
  a.pfz = pfz.data();
  a.pwx = pwx.data();
  a.pwy = pwy.data();
  a.pwz = pwz.data();
  a.hux = hux.data();
  a.huy = huy.data();
  a.huz = huz.data();
  const auto& c = pair_coef;
  a.k_n = c[0][0].k_n;
  a.gamma_n = c[0][0].gamma_n;
  a.k_g = c[0][0].k_g;
  a.u_reset2 = c[0][0].u_reset * c[0][0].u_reset;
  a.dt = dt;
  a.half_grow = 0.5 * grow;
  a.period = L;
  a.inv_period = 1.0 / L;
  a.blow_up = kBlowUpOverlap;
  for (int t = 0; t < 4; ++t) {
    a.gamma_s[t] = c[t / 2][t % 2].gamma_s;
    a.mu[t] = c[t / 2][t % 2].mu;
  }
  // Fixed blocks of pairs (independent of the thread count) keep the bits the same for any
  // number of threads.
  constexpr std::size_t kBlock = 512;
  const std::size_t np = nl.pairs();
  const std::size_t nblocks = (np + kBlock - 1) / kBlock;
  double worst = 0.0;
#pragma omp parallel for schedule(static) num_threads(threads) reduction(max : worst)
  for (std::size_t b = 0; b < nblocks; ++b)
    worst = std::max(worst, pair_kernel.fn(a, b * kBlock, std::min(np, (b + 1) * kBlock)));
  if (worst > 0.0) report_blow_up();
}

void Simulation::Impl::gather_partner_forces() {
  // Each particle adds the pairs it owns and subtracts those it is partner in, in list order.
  const std::size_t n = p.size();
  const bool tangential = features.friction || features.history;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) {
    double fx = 0, fy = 0, fz = 0, wx = 0, wy = 0, wz = 0;
    for (std::uint32_t q = nl.start[i]; q < nl.start[i + 1]; ++q) {
      fx += pfx[q];
      fy += pfy[q];
      fz += pfz[q];
      if (tangential) {
        wx += pwx[q];
        wy += pwy[q];
        wz += pwz[q];
      }
    }
    for (std::uint32_t k = nl.rev_start[i]; k < nl.rev_start[i + 1]; ++k) {
      const std::uint32_t q = nl.rev_pair[k];
      fx -= pfx[q];
      fy -= pfy[q];
      fz -= pfz[q];
      if (tangential) {
        wx += pwx[q];
        wy += pwy[q];
        wz += pwz[q];
      }
    }
    const double di = p.diameter[i];
    p.fx[i] = fx;
    p.fy[i] = fy;
    p.fz[i] = fz;
    p.tx[i] = -di * wx;
    p.ty[i] = -di * wy;
    p.tz[i] = -di * wz;
  }
}

template <bool kF, bool kH>
void Simulation::Impl::wall_forces() {
  // The curved wall acts like a contact with an image grain of the same diameter centred on
  // the wall surface and moving rigidly with it (v = Omega z x r, spin Omega z): Eq. (4) then
  // gives the wall's surface velocity at the contact point. Contact while R - rho < d_i, so
  // grain centres stay about d_i from the wall and the effective bore is about D - 1.
  const std::size_t m = wall_list.size();
  double worst = 0.0;
  const double W = omega;
#pragma omp parallel for schedule(static) num_threads(threads) reduction(max : worst)
  for (std::size_t k = 0; k < m; ++k) {
    const std::uint32_t i = wall_list[k];
    const double xi = p.x[i], yi = p.y[i];
    const double rho = std::sqrt(xi * xi + yi * yi);
    const double gap = R - rho;
    const double dd = grow * p.diameter[i];
    if (gap >= dd) {
      if constexpr (kH) p.uwx[i] = p.uwy[i] = p.uwz[i] = 0.0;
      continue;
    }
    worst = std::max(worst, (dd - gap) / dd);
    const double nx = xi / rho, ny = yi / rho;
    const Vec3 rij{-gap * nx, -gap * ny, 0.0};
    const Vec3 vwall{-W * R * ny, W * R * nx, 0.0};
    const Vec3 vij{p.vx[i] - vwall.x, p.vy[i] - vwall.y, p.vz[i]};
    const Vec3 wbar{0.5 * p.wx[i], 0.5 * p.wy[i], 0.5 * (p.wz[i] + W)};
    Vec3 u{0, 0, 0};
    if constexpr (kH) u = {p.uwx[i], p.uwy[i], p.uwz[i]};
    const auto res = detail::evaluate_contact<true, kF, kH>(rij, gap, dd, vij, wbar,
                                                            wall_coef[p.species[i]], dt, u);
    if constexpr (kH) {
      p.uwx[i] = u.x;
      p.uwy[i] = u.y;
      p.uwz[i] = u.z;
    }
    p.fx[i] += res.f.x;
    p.fy[i] += res.f.y;
    p.fz[i] += res.f.z;
    if constexpr (kF || kH) {
      const Vec3 t = detail::cross(rij, res.ft);  // torque -(1/2) r_ij x f_t
      p.tx[i] -= 0.5 * t.x;
      p.ty[i] -= 0.5 * t.y;
      p.tz[i] -= 0.5 * t.z;
    }
  }
  if (worst > kBlowUpOverlap) report_blow_up();
}

template <bool kF, bool kH>
void Simulation::Impl::grain_wall_forces() {
  // Each lattice grain k is a contact like a pair's (Eqs. 1-5) with a grain of diameter d_w
  // moving rigidly with the wall: v_k = Omega z x r_k, spin Omega z; with the wall's spring,
  // each contact keeps its own slip u (lattice_slips). Torque on i: -d_i / (d_i + d_w) r_ik x f_t.
  const std::size_t m = wall_list.size();
  const double W = omega, dw = lattice.d_w, angle = wall_angle;
  double worst = 0.0;
  std::int64_t overflows = 0, backstops = 0;
#pragma omp parallel for schedule(static) num_threads(threads) reduction(max : worst) \
    reduction(+ : overflows, backstops)
  for (std::size_t k = 0; k < m; ++k) {
    const std::uint32_t i = wall_list[k];
    const double di = p.diameter[i], xi = p.x[i], yi = p.y[i], zi = p.z[i];
    // Backstop: a smooth wall at the lattice's centre surface, met when a grain's own surface
    // reaches it (f_v and f_d only). Grains still growing from a dense start are smaller than
    // the lattice's holes; full-size ones rest at least 0.6 from it (on the lattice grains).
    const double rho = std::sqrt(xi * xi + yi * yi), reach = 0.5 * grow * di;
    if (R - rho < reach) {
      const double nx = xi / rho, ny = yi / rho;
      const double f = -cap_k_n * (reach - (R - rho)) - cap_gamma_n * (p.vx[i] * nx + p.vy[i] * ny);
      p.fx[i] += f * nx;
      p.fy[i] += f * ny;
      if (grow == 1.0) ++backstops;
    }
    // The grain's present diameter (grow d_i while a dense start grows; d_w does not grow)
    // sets the contact distance, the torque lever and the contact point's spin alike.
    const double dg = grow * di;
    const double dij = 0.5 * (dg + dw);
    const double lever = dg / (dg + dw);
    const Vec3 wbar{lever * p.wx[i], lever * p.wy[i], lever * p.wz[i] + (dw / (dg + dw)) * W};
    const auto& coef = wall_coef[p.species[i]];
    double fx = 0, fy = 0, fz = 0, tx = 0, ty = 0, tz = 0;
    detail::LatticeSlips::Writer next;
    lattice.for_each_near(xi, yi, zi, dij, angle,
                          [&](double bx, double by, double bz, std::uint32_t site) {
                            const Vec3 rij{xi - bx, yi - by, zi - bz};
                            const double dist = std::sqrt(detail::dot(rij, rij));
                            worst = std::max(worst, (dij - dist) / dij);
                            const Vec3 vij{p.vx[i] + W * by, p.vy[i] - W * bx, p.vz[i]};
                            Vec3 u{0, 0, 0};
                            if constexpr (kH) u = lattice_slips.find(i, site);
                            const auto res = detail::evaluate_contact < true, kF || kH,
                                       kH > (rij, dist, dij, vij, wbar, coef, dt, u);
                            if constexpr (kH) next.add(site, u);
                            fx += res.f.x;
                            fy += res.f.y;
                            fz += res.f.z;
                            if constexpr (kF || kH) {
                              const Vec3 t = detail::cross(rij, res.ft);
                              tx -= lever * t.x;
                              ty -= lever * t.y;
                              tz -= lever * t.z;
                            }
                          });
    if constexpr (kH) {
      lattice_slips.store(i, next);
      overflows += next.overflow ? 1 : 0;
    }
    p.fx[i] += fx;
    p.fy[i] += fy;
    p.fz[i] += fz;
    if constexpr (kF || kH) {
      p.tx[i] += tx;
      p.ty[i] += ty;
      p.tz[i] += tz;
    }
  }
  lattice_overflows += overflows;
  lattice_backstops += backstops;
  if (worst > kBlowUpOverlap) report_blow_up();
}

double Simulation::Impl::grain_wall_overlap(std::size_t i) const {
  const double dij = 0.5 * (grow * p.diameter[i] + lattice.d_w);
  double worst = -1.0;
  lattice.for_each_near(
      p.x[i], p.y[i], p.z[i], dij, wall_angle, [&](double bx, double by, double bz, std::uint32_t) {
        const double dx = p.x[i] - bx, dy = p.y[i] - by, dz = p.z[i] - bz;
        worst = std::max(worst, (dij - std::sqrt(dx * dx + dy * dy + dz * dz)) / dij);
      });
  return worst;
}

void Simulation::Impl::cap_forces() {
  // Smooth flat end caps: only f_v and f_d, contact while the distance to the cap is < d_i.
  const std::size_t m = cap_list.size();
  double worst = 0.0;
#pragma omp parallel for schedule(static) num_threads(threads) reduction(max : worst)
  for (std::size_t k = 0; k < m; ++k) {
    const std::uint32_t i = cap_list[k];
    const double dd = grow * p.diameter[i];
    const double zi = p.z[i];
    if (zi < dd) {
      worst = std::max(worst, (dd - zi) / dd);
      p.fz[i] += cap_k_n * (dd - zi) - cap_gamma_n * p.vz[i];
    }
    const double top = L - zi;
    if (top < dd) {
      worst = std::max(worst, (dd - top) / dd);
      p.fz[i] -= cap_k_n * (dd - top) + cap_gamma_n * p.vz[i];
    }
  }
  if (worst > kBlowUpOverlap) report_blow_up();
}

void Simulation::Impl::report_blow_up() {
  // Find the deepest overlap (serially: this only runs once, on the way out).
  const std::size_t n = p.size();
  double worst = -1, overlap = 0;
  std::uint32_t who = 0, other = 0;
  std::string what = "particle";
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t q = nl.start[i]; q < nl.start[i + 1]; ++q) {
      const std::uint32_t j = nl.partner[q];
      double dz = p.z[i] - p.z[j];
      if (features.periodic) dz -= L * std::nearbyint(dz / L);
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
      const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double dij = 0.5 * grow * (p.diameter[i] + p.diameter[j]);
      if ((dij - dist) / dij > worst) {
        worst = (dij - dist) / dij;
        overlap = dij - dist;
        who = p.id[i];
        other = p.id[j];
        what = "particle";
      }
    }
    const double dd = grow * p.diameter[i];
    const double gap = R - std::sqrt(p.x[i] * p.x[i] + p.y[i] * p.y[i]);
    const double frac = grain_wall ? grain_wall_overlap(i) : (dd - gap) / dd;
    if (frac > worst) {
      worst = frac;
      overlap = grain_wall ? frac * 0.5 * (grow * p.diameter[i] + lattice.d_w) : dd - gap;
      who = p.id[i];
      what = "wall";
    }
  }
  std::ostringstream msg;
  msg << "blow-up at step " << step << ": particle " << who << " overlaps ";
  if (what == "wall")
    msg << (grain_wall ? "a grain of the curved wall" : "the curved wall");
  else
    msg << "particle " << other;
  msg << " by " << overlap << " (" << 100.0 * worst << "% of the contact diameter); "
      << blow_up_hint(scene);
  throw SimulationError(msg.str(), step, who, overlap);
}

void Simulation::Impl::compute_forces() {
  const auto& f = features;
  pair_forces();
  gather_partner_forces();
  const bool wall_tangential = scene.force.wall_friction;
  if (grain_wall) {
    if (lattice_history && wall_tangential)
      grain_wall_forces<true, true>();
    else if (wall_tangential && f.friction)
      grain_wall_forces<true, false>();
    else
      grain_wall_forces<false, false>();
  } else if (wall_history && wall_tangential)
    wall_forces<true, true>();
  else if (wall_tangential && f.friction)
    wall_forces<true, false>();
  else
    wall_forces<false, false>();
  if (!f.periodic) cap_forces();
}

void Simulation::Impl::do_step() {
  kick_drift();
  wall_angle += omega * dt;  // the wall where the drifted grains meet it
  if (need_rebuild) rebuild();
  // Grains placed below full size grow at a fixed rate; the schedule depends only on the
  // current scale, so a restart continues it bit for bit.
  if (grow < 1.0) grow = std::min(1.0, grow + dt / kGrowTime);
  compute_forces();
  kick();
  ++step;
  time += dt;
  phase += std::abs(omega) * dt;  // angle turned, whatever the direction
}

// ---- Simulation ----

Simulation::Simulation(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.configure(scene);
  std::vector<ParticleSpec> specs;
  if (scene.fill.initial == InitialState::kParticleList) {
    specs = scene.fill.particles;
  } else if (scene.fill.initial == InitialState::kFromFile) {
    throw std::invalid_argument(
        "fill.from_file: load the file with grancyl::io (RunDriver does) and pass its particles "
        "as fill.particles");
  } else {
    auto init = detail::make_lattice_state(scene);
    specs = std::move(init.particles);
    m.grow = init.grow;
  }
  m.set_particles(std::move(specs));
  m.choose_packing();
  double d_max = 0;
  for (double d : m.p.diameter) d_max = std::max(d_max, d);
  m.nl.configure(scene.drum.diameter, scene.drum.length, scene.drum.periodic,
                 d_max + scene.neighbour.skin, scene.neighbour.skin);
  m.rebuild();
  m.compute_forces();  // forces at t = 0 for the first half-kick
}

Simulation::Simulation(const Scene& scene, SimulationState state)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.configure(scene);
  m.p = std::move(state.particles);
  m.choose_packing();
  m.step = state.step;
  m.time = state.time;
  m.omega = state.omega;
  m.phase = state.phase;
  m.wall_angle = state.wall_angle;
  m.grow = state.grow;
  double d_max = 0;
  for (double d : m.p.diameter) d_max = std::max(d_max, d);
  m.nl.configure(scene.drum.diameter, scene.drum.length, scene.drum.periodic,
                 d_max + scene.neighbour.skin, scene.neighbour.skin);
  m.ref_x = std::move(state.ref_x);
  m.ref_y = std::move(state.ref_y);
  m.ref_z = std::move(state.ref_z);
  if (m.lattice_history) m.lattice_slips.resize(m.p.size());
  if (m.ref_x.size() != m.p.size() ||
      !m.nl.in_cell_order(m.ref_x.data(), m.ref_y.data(), m.ref_z.data(), m.p.size())) {
    // No reference positions, or a state sorted for another cell grid (another build or
    // skin): start a fresh list. The history is restored below by particle ids.
    m.rebuild(/*keep_forces=*/true);
  } else {
    m.build_lists_from(m.ref_x, m.ref_y, m.ref_z);
    m.resize_pair_buffers();
    m.need_rebuild = false;
  }
  if (m.lattice_history) {
    std::unordered_map<std::uint32_t, std::size_t> index;
    index.reserve(m.p.size());
    for (std::size_t i = 0; i < m.p.size(); ++i) index[m.p.id[i]] = i;
    for (const auto& c : state.wall_contacts) {
      const auto it = index.find(c.id);
      if (it != index.end()) m.lattice_slips.put(it->second, c.site, {c.ux, c.uy, c.uz});
    }
  }
  if (m.features.history) {
    std::unordered_map<std::uint64_t, const ContactRecord*> by_pair;
    by_pair.reserve(state.contacts.size() * 2);
    for (const auto& c : state.contacts)
      by_pair[(static_cast<std::uint64_t>(c.id_i) << 32) | c.id_j] = &c;
    const std::size_t n = m.p.size();
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t q = m.nl.start[i]; q < m.nl.start[i + 1]; ++q) {
        const std::uint64_t a = m.p.id[i], b = m.p.id[m.nl.partner[q]];
        double sgn = 1.0;
        auto it = by_pair.find((a << 32) | b);
        if (it == by_pair.end()) {
          it = by_pair.find((b << 32) | a);
          sgn = -1.0;
        }
        if (it == by_pair.end()) {
          m.hux[q] = m.huy[q] = m.huz[q] = 0.0;
          continue;
        }
        m.hux[q] = sgn * it->second->ux;
        m.huy[q] = sgn * it->second->uy;
        m.huz[q] = sgn * it->second->uz;
      }
  }
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::step() {
  impl_->do_step();
}
void Simulation::run(std::int64_t steps) {
  for (std::int64_t k = 0; k < steps; ++k) impl_->do_step();
}
std::int64_t Simulation::step_count() const {
  return impl_->step;
}
double Simulation::time() const {
  return impl_->time;
}
double Simulation::revolutions() const {
  return impl_->phase / (2.0 * std::numbers::pi);
}
double Simulation::omega() const {
  return impl_->omega;
}
void Simulation::set_omega(double w) {
  impl_->omega = w;
}
const Scene& Simulation::scene() const {
  return impl_->scene;
}
const Particles& Simulation::particles() const {
  return impl_->p;
}
int Simulation::threads() const {
  return impl_->threads;
}
void Simulation::set_threads(int t) {
  impl_->threads = t > 0 ? t : omp_get_max_threads();
}

std::vector<ContactRecord> Simulation::contact_history() const {
  const auto& m = *impl_;
  std::vector<ContactRecord> out;
  if (!m.features.history) return out;
  const std::size_t n = m.p.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t q = m.nl.start[i]; q < m.nl.start[i + 1]; ++q)
      if (m.hux[q] != 0.0 || m.huy[q] != 0.0 || m.huz[q] != 0.0)
        out.push_back({m.p.id[i], m.p.id[m.nl.partner[q]], m.hux[q], m.huy[q], m.huz[q]});
  return out;
}

SimulationState Simulation::save_state() const {
  const auto& m = *impl_;
  SimulationState s;
  s.particles = m.p;
  s.ref_x = m.ref_x;
  s.ref_y = m.ref_y;
  s.ref_z = m.ref_z;
  s.contacts = contact_history();
  m.lattice_slips.for_each([&](std::size_t i, std::uint32_t site, Vec3 u) {
    s.wall_contacts.push_back({m.p.id[i], site, u.x, u.y, u.z});
  });
  s.step = m.step;
  s.time = m.time;
  s.omega = m.omega;
  s.phase = m.phase;
  s.wall_angle = m.wall_angle;
  s.grow = m.grow;
  return s;
}

NeighbourStats Simulation::neighbour_stats() const {
  const auto& m = *impl_;
  NeighbourStats st;
  const std::size_t n = m.p.size();
  if (n == 0) return st;
  std::size_t contacts = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t q = m.nl.start[i]; q < m.nl.start[i + 1]; ++q) {
      const std::uint32_t j = m.nl.partner[q];
      double dz = m.p.z[i] - m.p.z[j];
      if (m.features.periodic) dz -= m.L * std::nearbyint(dz / m.L);
      const double dx = m.p.x[i] - m.p.x[j], dy = m.p.y[i] - m.p.y[j];
      const double dij = 0.5 * m.grow * (m.p.diameter[i] + m.p.diameter[j]);
      if (dx * dx + dy * dy + dz * dz < dij * dij) ++contacts;
    }
  st.neighbours_per_particle = static_cast<double>(m.nl.pairs()) / static_cast<double>(n);
  st.contacts_per_particle = 2.0 * static_cast<double>(contacts) / static_cast<double>(n);
  st.wall_candidates = static_cast<double>(m.wall_list.size()) / static_cast<double>(n);
  st.rebuilds = m.rebuilds;
  auto cap = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  const auto& p = m.p;
  std::size_t bytes = 0;
  for (const auto* v :
       {&p.x,        &p.y,           &p.z,     &p.vx,    &p.vy,     &p.vz,  &p.wx,      &p.wy,
        &p.wz,       &p.fx,          &p.fy,    &p.fz,    &p.tx,     &p.ty,  &p.tz,      &p.diameter,
        &p.inv_mass, &p.inv_inertia, &p.uwx,   &p.uwy,   &p.uwz,    &m.hux, &m.huy,     &m.huz,
        &m.pfx,      &m.pfy,         &m.pfz,   &m.pwx,   &m.pwy,    &m.pwz, &m.old_hux, &m.old_huy,
        &m.old_huz,  &m.ref_x,       &m.ref_y, &m.ref_z, &m.scratch})
    bytes += cap(*v);
  bytes += cap(p.species) + cap(p.id) + cap(m.old_start) + cap(m.old_partner) + cap(m.wall_list) +
           cap(m.cap_list) + cap(m.perm) + cap(m.inv_perm) + cap(m.scratch_u32) + cap(m.owner) +
           cap(m.species32) + cap(m.rec_store) + m.nl.bytes() + m.lattice_slips.bytes();
  for (const auto* parts : {&m.wall_parts, &m.cap_parts})
    for (const auto& v : *parts) bytes += cap(v);
  st.bytes = bytes;
  st.wall_slot_overflows = m.lattice_overflows;
  st.wall_backstop_contacts = m.lattice_backstops;
  return st;
}

double Simulation::kinetic_energy() const {
  const auto& p = impl_->p;
  double e = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = 1.0 / p.inv_mass[i], I = 1.0 / p.inv_inertia[i];
    e += 0.5 * m * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    e += 0.5 * I * (p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i]);
  }
  return e;
}

double Simulation::potential_energy() const {
  const auto& m = *impl_;
  const auto& p = m.p;
  double e = 0;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    e += m.g * (1.0 / p.inv_mass[i]) * p.y[i];
    for (std::uint32_t q = m.nl.start[i]; q < m.nl.start[i + 1]; ++q) {
      const std::uint32_t j = m.nl.partner[q];
      double dz = p.z[i] - p.z[j];
      if (m.features.periodic) dz -= m.L * std::nearbyint(dz / m.L);
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
      const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double dij = 0.5 * m.grow * (p.diameter[i] + p.diameter[j]);
      if (dist < dij) e += 0.5 * m.scene.force.k_n * (dij - dist) * (dij - dist);
    }
    const double dd = m.grow * p.diameter[i];
    const double gap = m.R - std::sqrt(p.x[i] * p.x[i] + p.y[i] * p.y[i]);
    if (m.grain_wall) {
      // Each lattice grain in contact, as a pair (f_v at d_ij = (d_i + d_w) / 2), and the
      // backstop at the lattice's centre surface (met at d_i / 2; its k_n is the caps').
      const double dij = 0.5 * (dd + m.lattice.d_w);
      m.lattice.for_each_near(p.x[i], p.y[i], p.z[i], dij, m.wall_angle,
                              [&](double bx, double by, double bz, std::uint32_t) {
                                const double dx = p.x[i] - bx, dy = p.y[i] - by, dz = p.z[i] - bz;
                                const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
                                e += 0.5 * m.scene.force.k_n * (dij - dist) * (dij - dist);
                              });
      if (gap < 0.5 * dd) e += 0.5 * m.cap_k_n * (0.5 * dd - gap) * (0.5 * dd - gap);
    } else if (gap < dd) {
      e += 0.5 * m.scene.force.k_n * (dd - gap) * (dd - gap);
    }
    if (!m.features.periodic) {
      if (p.z[i] < dd) e += 0.5 * m.scene.force.k_n * (dd - p.z[i]) * (dd - p.z[i]);
      if (m.L - p.z[i] < dd)
        e += 0.5 * m.scene.force.k_n * (dd - m.L + p.z[i]) * (dd - m.L + p.z[i]);
    }
  }
  return e;
}

}  // namespace grancyl
