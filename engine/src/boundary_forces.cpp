// Forces of the drum on the grains: the rough rotating curved wall (an image grain, or a lattice
// of fixed grains), and the smooth end caps.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "grancyl/scene_warnings.hpp"
#include "simulation_impl.hpp"

namespace grancyl {

using detail::Vec3;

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

void Simulation::Impl::boundary_forces() {
  // One instantiation per combination of the wall's terms: a scene pays only for what it uses.
  const auto& f = features;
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

}  // namespace grancyl
