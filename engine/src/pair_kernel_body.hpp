// The body of the pair kernel, included by one source file per instruction set. Everything
// here has internal linkage so the per-ISA copies never mix at link time.
#pragma once

#include "pair_kernel.hpp"

namespace grancyl::detail {
namespace {

template <bool kF, bool kH, bool kT, bool kP>
double pair_kernel(const PairKernelArgs& a, std::size_t q0, std::size_t q1) {
  double worst = 0.0;
  const double k_n = a.k_n, gamma_n = a.gamma_n, k_g = a.k_g, dt = a.dt, hg = a.half_grow;
#pragma omp simd reduction(max : worst)
  for (std::size_t q = q0; q < q1; ++q) {
    const std::uint32_t i = a.owner[q], j = a.partner[q];
    const double dx = a.x[i] - a.x[j], dy = a.y[i] - a.y[j];
    double dz = a.z[i] - a.z[j];
    if constexpr (kP) dz -= a.period * __builtin_nearbyint(dz * a.inv_period);
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double di = a.d[i], dj = a.d[j];
    const double dij = hg * (di + dj);
    const bool contact = r2 < dij * dij;
    const double dist = __builtin_sqrt(contact ? r2 : dij * dij);
    const double inv = 1.0 / dist;
    const double nx = dx * inv, ny = dy * inv, nz = dz * inv;  // r_hat_ij
    const double vx = a.vx[i] - a.vx[j], vy = a.vy[i] - a.vy[j], vz = a.vz[i] - a.vz[j];
    const double vn = nx * vx + ny * vy + nz * vz;
    const double fn = k_n * (dij - dist) - gamma_n * vn;  // Eqs. (1) + (2), along r_hat
    double fx = fn * nx, fy = fn * ny, fz = fn * nz;
    double wx = 0, wy = 0, wz = 0;
    double ux = 0, uy = 0, uz = 0;
    if constexpr (kF || kH) {
      int pair_type = 0;
      if constexpr (kT) pair_type = 2 * a.species[i] + a.species[j];
      const double mu = kT ? a.mu[pair_type] : a.mu[0];
      const double cap = mu * __builtin_fabs(fn);  // mu |f_n|
      const double inv_dsum = 1.0 / (di + dj);
      // Eq. (4): v_s = v_ij - (r_hat . v_ij) r_hat - wbar x r_ij.
      const double bx = (di * a.wx[i] + dj * a.wx[j]) * inv_dsum;
      const double by = (di * a.wy[i] + dj * a.wy[j]) * inv_dsum;
      const double bz = (di * a.wz[i] + dj * a.wz[j]) * inv_dsum;
      const double sx = vx - vn * nx - (by * dz - bz * dy);
      const double sy = vy - vn * ny - (bz * dx - bx * dz);
      const double sz = vz - vn * nz - (bx * dy - by * dx);
      double tx = 0, ty = 0, tz = 0;
      if constexpr (kF) {
        // Eq. (3): f_s = -min(gamma_s |v_s|, mu |f_n|) v_hat_s.
        const double gs = kT ? a.gamma_s[pair_type] : a.gamma_s[0];
        const double s2 = sx * sx + sy * sy + sz * sz;
        const double sm = __builtin_sqrt(s2);
        const double fs = gs * sm < cap ? gs * sm : cap;
        const double factor = s2 > 0.0 ? -fs / (s2 > 0.0 ? sm : 1.0) : 0.0;
        tx = factor * sx; ty = factor * sy; tz = factor * sz;
      }
      if constexpr (kH) {
        // Eq. (5): u += v_s dt; reset past u_reset; f_g = -k_g u capped by mu |f_n|.
        ux = a.hux[q] + dt * sx; uy = a.huy[q] + dt * sy; uz = a.huz[q] + dt * sz;
        double u2 = ux * ux + uy * uy + uz * uz;
        const bool reset = u2 > a.u_reset2;
        ux = reset ? 0.0 : ux; uy = reset ? 0.0 : uy; uz = reset ? 0.0 : uz;
        u2 = reset ? 0.0 : u2;
        const double fg = k_g * __builtin_sqrt(u2);
        const double scale = fg > cap ? cap / (fg > cap ? fg : 1.0) : 1.0;
        tx -= k_g * scale * ux; ty -= k_g * scale * uy; tz -= k_g * scale * uz;
      }
      fx += tx; fy += ty; fz += tz;
      // Torques: tau_i = -d_i w, tau_j = -d_j w with w = r_ij x f_t / (d_i + d_j).
      wx = (dy * tz - dz * ty) * inv_dsum;
      wy = (dz * tx - dx * tz) * inv_dsum;
      wz = (dx * ty - dy * tx) * inv_dsum;
    }
    a.pfx[q] = contact ? fx : 0.0;
    a.pfy[q] = contact ? fy : 0.0;
    a.pfz[q] = contact ? fz : 0.0;
    if constexpr (kF || kH) {
      a.pwx[q] = contact ? wx : 0.0;
      a.pwy[q] = contact ? wy : 0.0;
      a.pwz[q] = contact ? wz : 0.0;
    }
    if constexpr (kH) {  // separated pairs drop their history
      a.hux[q] = contact ? ux : 0.0;
      a.huy[q] = contact ? uy : 0.0;
      a.huz[q] = contact ? uz : 0.0;
    }
    const double overlap = contact ? (dij - dist) / dij : 0.0;
    worst = overlap > worst ? overlap : worst;
  }
  return worst;
}

PairKernelFn pair_kernel_table(int features) {
  static constexpr PairKernelFn table[16] = {
      pair_kernel<false, false, false, false>, pair_kernel<false, false, false, true>,
      pair_kernel<false, false, true, false>,  pair_kernel<false, false, true, true>,
      pair_kernel<false, true, false, false>,  pair_kernel<false, true, false, true>,
      pair_kernel<false, true, true, false>,   pair_kernel<false, true, true, true>,
      pair_kernel<true, false, false, false>,  pair_kernel<true, false, false, true>,
      pair_kernel<true, false, true, false>,   pair_kernel<true, false, true, true>,
      pair_kernel<true, true, false, false>,   pair_kernel<true, true, false, true>,
      pair_kernel<true, true, true, false>,    pair_kernel<true, true, true, true>};
  return table[features & 15];
}

}  // namespace
}  // namespace grancyl::detail
