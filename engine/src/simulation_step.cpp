// One leapfrog step: half kick and drift, list check, forces, closing half kick; the pair forces
// and their order-independent sums.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "grancyl/scene_warnings.hpp"
#include "simulation_impl.hpp"

namespace grancyl {

namespace {

// Grains placed at reduced size grow by (1 / kGrowTime) of full size per time unit.
constexpr double kGrowTime = 5.0;  // MD time units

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

void Simulation::Impl::compute_forces() {
  pair_forces();
  gather_partner_forces();
  boundary_forces();  // adds to the pair sums: f and tau are complete after it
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

}  // namespace grancyl
