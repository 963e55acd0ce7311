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
  const double u_reset2 = a.u_reset2, period = a.period, inv_period = a.inv_period;
  const double blow_up = a.blow_up;
  // Every array in a restrict-qualified local: stores to the outputs cannot alias the inputs
  // (or the argument struct), which is what lets the compiler vectorise over pairs.
  const double* __restrict X = a.x;
  const double* __restrict Y = a.y;
  const double* __restrict Z = a.z;
  const double* __restrict VX = a.vx;
  const double* __restrict VY = a.vy;
  const double* __restrict VZ = a.vz;
  const double* __restrict WX = a.wx;
  const double* __restrict WY = a.wy;
  const double* __restrict WZ = a.wz;
  const double* __restrict D = a.d;
  const std::int32_t* __restrict SP = a.species;
  const std::uint32_t* __restrict OWN = a.owner;
  const std::uint32_t* __restrict PAR = a.partner;
  double* __restrict PFX = a.pfx;
  double* __restrict PFY = a.pfy;
  double* __restrict PFZ = a.pfz;
  double* __restrict PWX = a.pwx;
  double* __restrict PWY = a.pwy;
  double* __restrict PWZ = a.pwz;
  double* __restrict HUX = a.hux;
  double* __restrict HUY = a.huy;
  double* __restrict HUZ = a.huz;
  // The species table is symmetric: small-small, small-big, big-big by c_i + c_j. Selects
  // instead of a table lookup keep the loop vectorisable.
  const double gs_ss = a.gamma_s[0], gs_sb = a.gamma_s[1], gs_bb = a.gamma_s[3];
  const double mu_ss = a.mu[0], mu_sb = a.mu[1], mu_bb = a.mu[3];
#pragma omp simd reduction(max : worst)
  for (std::size_t q = q0; q < q1; ++q) {
    const std::uint32_t i = OWN[q], j = PAR[q];
    const double dx = X[i] - X[j], dy = Y[i] - Y[j];
    double dz = Z[i] - Z[j];
    if constexpr (kP) dz -= period * __builtin_nearbyint(dz * inv_period);
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double di = D[i], dj = D[j];
    const double dij = hg * (di + dj);
    const bool contact = r2 < dij * dij;
    const double dist = __builtin_sqrt(contact ? r2 : dij * dij);
    const double inv = 1.0 / dist;
    const double nx = dx * inv, ny = dy * inv, nz = dz * inv;  // r_hat_ij
    const double vx = VX[i] - VX[j], vy = VY[i] - VY[j], vz = VZ[i] - VZ[j];
    const double vn = nx * vx + ny * vy + nz * vz;
    const double fn = k_n * (dij - dist) - gamma_n * vn;  // Eqs. (1) + (2), along r_hat
    double fx = fn * nx, fy = fn * ny, fz = fn * nz;
    double wx = 0, wy = 0, wz = 0;
    double ux = 0, uy = 0, uz = 0;
    if constexpr (kF || kH) {
      int pair_type = 0;
      if constexpr (kT) pair_type = SP[i] + SP[j];
      const double mu = kT ? (pair_type == 0 ? mu_ss : pair_type == 1 ? mu_sb : mu_bb) : mu_ss;
      const double cap = mu * __builtin_fabs(fn);  // mu |f_n|
      const double inv_dsum = 1.0 / (di + dj);
      // Eq. (4): v_s = v_ij - (r_hat . v_ij) r_hat - wbar x r_ij.
      const double bx = (di * WX[i] + dj * WX[j]) * inv_dsum;
      const double by = (di * WY[i] + dj * WY[j]) * inv_dsum;
      const double bz = (di * WZ[i] + dj * WZ[j]) * inv_dsum;
      const double sx = vx - vn * nx - (by * dz - bz * dy);
      const double sy = vy - vn * ny - (bz * dx - bx * dz);
      const double sz = vz - vn * nz - (bx * dy - by * dx);
      double tx = 0, ty = 0, tz = 0;
      if constexpr (kF) {
        // Eq. (3): f_s = -min(gamma_s |v_s|, mu |f_n|) v_hat_s.
        const double gs = kT ? (pair_type == 0 ? gs_ss : pair_type == 1 ? gs_sb : gs_bb) : gs_ss;
        const double s2 = sx * sx + sy * sy + sz * sz;
        const double sm = __builtin_sqrt(s2);
        const double fs = gs * sm < cap ? gs * sm : cap;
        const double factor = s2 > 0.0 ? -fs / (s2 > 0.0 ? sm : 1.0) : 0.0;
        tx = factor * sx;
        ty = factor * sy;
        tz = factor * sz;
      }
      if constexpr (kH) {
        // Eq. (5): u += v_s dt; reset past u_reset; f_g = -k_g u capped by mu |f_n|.
        ux = HUX[q] + dt * sx;
        uy = HUY[q] + dt * sy;
        uz = HUZ[q] + dt * sz;
        double u2 = ux * ux + uy * uy + uz * uz;
        const bool reset = u2 > u_reset2;
        ux = reset ? 0.0 : ux;
        uy = reset ? 0.0 : uy;
        uz = reset ? 0.0 : uz;
        u2 = reset ? 0.0 : u2;
        const double fg = k_g * __builtin_sqrt(u2);
        const double scale = fg > cap ? cap / (fg > cap ? fg : 1.0) : 1.0;
        tx -= k_g * scale * ux;
        ty -= k_g * scale * uy;
        tz -= k_g * scale * uz;
      }
      fx += tx;
      fy += ty;
      fz += tz;
      // Torques: tau_i = -d_i w, tau_j = -d_j w with w = r_ij x f_t / (d_i + d_j).
      wx = (dy * tz - dz * ty) * inv_dsum;
      wy = (dz * tx - dx * tz) * inv_dsum;
      wz = (dx * ty - dy * tx) * inv_dsum;
    }
    PFX[q] = contact ? fx : 0.0;
    PFY[q] = contact ? fy : 0.0;
    PFZ[q] = contact ? fz : 0.0;
    if constexpr (kF || kH) {
      PWX[q] = contact ? wx : 0.0;
      PWY[q] = contact ? wy : 0.0;
      PWZ[q] = contact ? wz : 0.0;
    }
    if constexpr (kH) {  // separated pairs drop their history
      HUX[q] = contact ? ux : 0.0;
      HUY[q] = contact ? uy : 0.0;
      HUZ[q] = contact ? uz : 0.0;
    }
    const double overlap = contact ? (dij - dist) - blow_up * dij : 0.0;
    worst = overlap > worst ? overlap : worst;
  }
  return worst;
}

[[maybe_unused]] PairKernelFn pair_kernel_table(int features) {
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
