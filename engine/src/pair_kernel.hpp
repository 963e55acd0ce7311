// The particle-pair force loop, Eqs. (1)-(5), over a flat block of neighbour-list pairs.
// Written branch-free (contact / cap / reset as selects) so the compiler vectorises it over
// pairs; the per-particle sums happen afterwards in a fixed order (gather), so the result
// does not depend on how blocks are spread over threads. This header is compiled once per
// instruction set (pair_kernel_*.cpp) and chosen at run time.
#pragma once

#include <cstddef>
#include <cstdint>

namespace grancyl::detail {

struct PairKernelArgs {
  // Particles (engine order).
  const double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz, *d;
  const std::int32_t* species;  // 32-bit so the species lookup vectorises with the doubles
  // The same particle data packed per grain for kernels that load whole records (see
  // kRecordDoubles); null for kernels that read the arrays above.
  const double* rec;
  // Pairs: owner i, partner j.
  const std::uint32_t *owner, *partner;
  // Per-pair outputs and history.
  double *pfx, *pfy, *pfz, *pwx, *pwy, *pwz;
  double *hux, *huy, *huz;
  // Coefficients: single set, or indexed by 2 c_i + c_j.
  double k_n, gamma_n, k_g, u_reset2, dt, half_grow, period, inv_period;
  double blow_up;  // overlap fraction of d_ij that counts as a blow-up
  double gamma_s[4], mu[4];
};

// Record of one grain for the packed kernels, 32-byte aligned quarters:
//   x y z d | vx vy vz c | wx wy wz 0   (c: species as 0.0 / 1.0)
inline constexpr std::size_t kRecordDoubles = 12;

// Returns the largest (d_ij - r_ij) - blow_up d_ij in the block, at least 0: positive means a
// pair overlaps by more than the blow-up fraction (a multiply, not a divide, per pair).
using PairKernelFn = double (*)(const PairKernelArgs&, std::size_t q0, std::size_t q1);

struct PairKernel {
  PairKernelFn fn = nullptr;
  bool packed = false;  // reads PairKernelArgs::rec (the caller packs it before each call)
};

// Index: friction 8 | history 4 | species table 2 | periodic 1. Picks the widest instruction
// set this CPU has (AVX-512, AVX2, baseline); GRANCYL_ISA=generic|avx2|avx512 overrides.
// All variants give the same bits: no FMA contraction, same operation order per pair.
PairKernel select_pair_kernel(int features);
const char* selected_pair_kernel_isa();

PairKernel pair_kernel_generic(int features);
PairKernel pair_kernel_avx2(int features);
PairKernel pair_kernel_avx512(int features);

}  // namespace grancyl::detail
