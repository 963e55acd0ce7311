// Pair kernel for AVX-512 (flags in engine/CMakeLists.txt): the same arithmetic as
// pair_kernel_body.hpp, operation for operation (so the bits agree with the other
// instruction sets), but the particle data come from records packed per grain. Eight pairs
// need 48 aligned 32-byte loads and 72 shuffles instead of the 176 single-element loads and
// inserts that GCC emits for the arrays (this CPU's hardware gathers are slower still).
// GCC 12's AVX-512 headers pass _mm512_undefined_pd() as the unused merge source of the
// unmasked shuffles, which -Wmaybe-uninitialized reports (GCC PR 105593).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>

#include "pair_kernel_body.hpp"

namespace grancyl::detail {
namespace {

struct Quarter {
  __m512d a, b, c, d;  // one field of the record quarter per vector, lane l = pair q + l
};

// Record quarter `off` (0, 4 or 8) of the eight grains at rec[l] -> four vectors in lane order.
inline Quarter load_quarter(const double* const* rec, int off) {
  const __m512d z01 = _mm512_insertf64x4(_mm512_zextpd256_pd512(_mm256_load_pd(rec[0] + off)),
                                         _mm256_load_pd(rec[1] + off), 1);
  const __m512d z23 = _mm512_insertf64x4(_mm512_zextpd256_pd512(_mm256_load_pd(rec[2] + off)),
                                         _mm256_load_pd(rec[3] + off), 1);
  const __m512d z45 = _mm512_insertf64x4(_mm512_zextpd256_pd512(_mm256_load_pd(rec[4] + off)),
                                         _mm256_load_pd(rec[5] + off), 1);
  const __m512d z67 = _mm512_insertf64x4(_mm512_zextpd256_pd512(_mm256_load_pd(rec[6] + off)),
                                         _mm256_load_pd(rec[7] + off), 1);
  // Within each 128-bit lane: lo = [a_k a_k+2], hi = [b_k b_k+2] (and c, d in the odd lanes).
  const __m512d ac0 = _mm512_unpacklo_pd(z01, z23);  // a0 a2 c0 c2 a1 a3 c1 c3
  const __m512d bd0 = _mm512_unpackhi_pd(z01, z23);  // b0 b2 d0 d2 b1 b3 d1 d3
  const __m512d ac1 = _mm512_unpacklo_pd(z45, z67);  // a4 a6 c4 c6 a5 a7 c5 c7
  const __m512d bd1 = _mm512_unpackhi_pd(z45, z67);
  const __m512i first = _mm512_set_epi64(13, 9, 12, 8, 5, 1, 4, 0);
  const __m512i third = _mm512_set_epi64(15, 11, 14, 10, 7, 3, 6, 2);
  return {_mm512_permutex2var_pd(ac0, first, ac1), _mm512_permutex2var_pd(bd0, first, bd1),
          _mm512_permutex2var_pd(ac0, third, ac1), _mm512_permutex2var_pd(bd0, third, bd1)};
}

inline __m512d add(__m512d a, __m512d b) {
  return _mm512_add_pd(a, b);
}
inline __m512d sub(__m512d a, __m512d b) {
  return _mm512_sub_pd(a, b);
}
inline __m512d mul(__m512d a, __m512d b) {
  return _mm512_mul_pd(a, b);
}
inline __m512d div(__m512d a, __m512d b) {
  return _mm512_div_pd(a, b);
}
// k ? b : a, the scalar code's selects.
inline __m512d pick(__mmask8 k, __m512d b, __m512d a) {
  return _mm512_mask_blend_pd(k, a, b);
}
inline __mmask8 less(__m512d a, __m512d b) {
  return _mm512_cmp_pd_mask(a, b, _CMP_LT_OQ);
}
inline __mmask8 greater(__m512d a, __m512d b) {
  return _mm512_cmp_pd_mask(a, b, _CMP_GT_OQ);
}
inline __mmask8 equal(__m512d a, __m512d b) {
  return _mm512_cmp_pd_mask(a, b, _CMP_EQ_OQ);
}

template <bool kF, bool kH, bool kT, bool kP>
double pair_kernel_packed(const PairKernelArgs& a, std::size_t q0, std::size_t q1) {
  const double* __restrict R = a.rec;
  const std::uint32_t* __restrict OWN = a.owner;
  const std::uint32_t* __restrict PAR = a.partner;
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
  const __m512d sign = _mm512_set1_pd(-0.0);
  const __m512d k_n = _mm512_set1_pd(a.k_n), gamma_n = _mm512_set1_pd(a.gamma_n);
  const __m512d k_g = _mm512_set1_pd(a.k_g), dt = _mm512_set1_pd(a.dt);
  const __m512d hg = _mm512_set1_pd(a.half_grow), u_reset2 = _mm512_set1_pd(a.u_reset2);
  const __m512d period = _mm512_set1_pd(a.period), inv_period = _mm512_set1_pd(a.inv_period);
  const __m512d gs_ss = _mm512_set1_pd(a.gamma_s[0]), gs_sb = _mm512_set1_pd(a.gamma_s[1]);
  const __m512d gs_bb = _mm512_set1_pd(a.gamma_s[3]);
  const __m512d mu_ss = _mm512_set1_pd(a.mu[0]), mu_sb = _mm512_set1_pd(a.mu[1]);
  const __m512d mu_bb = _mm512_set1_pd(a.mu[3]);
  const __m512d blow_up = _mm512_set1_pd(a.blow_up);
  __m512d worst = zero;
  std::size_t q = q0;
  for (; q + 8 <= q1; q += 8) {
    const double* ri[8];
    const double* rj[8];
    for (int l = 0; l < 8; ++l) {
      ri[l] = R + kRecordDoubles * OWN[q + l];
      rj[l] = R + kRecordDoubles * PAR[q + l];
    }
    const Quarter pi = load_quarter(ri, 0), pj = load_quarter(rj, 0);  // x y z d
    const __m512d dx = sub(pi.a, pj.a), dy = sub(pi.b, pj.b);
    __m512d dz = sub(pi.c, pj.c);
    if constexpr (kP)
      dz = sub(dz, mul(period, _mm512_roundscale_pd(mul(dz, inv_period), _MM_FROUND_TO_NEAREST_INT |
                                                                             _MM_FROUND_NO_EXC)));
    const __m512d r2 = add(add(mul(dx, dx), mul(dy, dy)), mul(dz, dz));
    const __m512d di = pi.d, dj = pj.d;
    const __m512d dij = mul(hg, add(di, dj));
    const __m512d dij2 = mul(dij, dij);
    const __mmask8 contact = less(r2, dij2);
    const __m512d dist = _mm512_sqrt_pd(pick(contact, r2, dij2));
    const __m512d inv = div(one, dist);
    const __m512d nx = mul(dx, inv), ny = mul(dy, inv), nz = mul(dz, inv);  // r_hat_ij
    const Quarter vi = load_quarter(ri, 4), vj = load_quarter(rj, 4);       // vx vy vz c
    const __m512d vx = sub(vi.a, vj.a), vy = sub(vi.b, vj.b), vz = sub(vi.c, vj.c);
    const __m512d vn = add(add(mul(nx, vx), mul(ny, vy)), mul(nz, vz));
    const __m512d fn = sub(mul(k_n, sub(dij, dist)), mul(gamma_n, vn));  // Eqs. (1) + (2)
    __m512d fx = mul(fn, nx), fy = mul(fn, ny), fz = mul(fn, nz);
    __m512d wx = zero, wy = zero, wz = zero, ux = zero, uy = zero, uz = zero;
    if constexpr (kF || kH) {
      __mmask8 ss = 0xff, sb = 0;
      if constexpr (kT) {
        const __m512d pair_type = add(vi.d, vj.d);  // c_i + c_j: 0 small-small, 1 mixed, 2 big-big
        ss = equal(pair_type, zero);
        sb = equal(pair_type, one);
      }
      const __m512d mu = kT ? pick(ss, mu_ss, pick(sb, mu_sb, mu_bb)) : mu_ss;
      const __m512d cap = mul(mu, _mm512_abs_pd(fn));  // mu |f_n|
      const __m512d inv_dsum = div(one, add(di, dj));
      const Quarter wi = load_quarter(ri, 8), wj = load_quarter(rj, 8);  // wx wy wz
      // Eq. (4): v_s = v_ij - (r_hat . v_ij) r_hat - wbar x r_ij.
      const __m512d bx = mul(add(mul(di, wi.a), mul(dj, wj.a)), inv_dsum);
      const __m512d by = mul(add(mul(di, wi.b), mul(dj, wj.b)), inv_dsum);
      const __m512d bz = mul(add(mul(di, wi.c), mul(dj, wj.c)), inv_dsum);
      const __m512d sx = sub(sub(vx, mul(vn, nx)), sub(mul(by, dz), mul(bz, dy)));
      const __m512d sy = sub(sub(vy, mul(vn, ny)), sub(mul(bz, dx), mul(bx, dz)));
      const __m512d sz = sub(sub(vz, mul(vn, nz)), sub(mul(bx, dy), mul(by, dx)));
      __m512d tx = zero, ty = zero, tz = zero;
      if constexpr (kF) {
        // Eq. (3): f_s = -min(gamma_s |v_s|, mu |f_n|) v_hat_s.
        const __m512d gs = kT ? pick(ss, gs_ss, pick(sb, gs_sb, gs_bb)) : gs_ss;
        const __m512d s2 = add(add(mul(sx, sx), mul(sy, sy)), mul(sz, sz));
        const __m512d sm = _mm512_sqrt_pd(s2);
        const __m512d gsm = mul(gs, sm);
        const __m512d fs = pick(less(gsm, cap), gsm, cap);
        const __mmask8 moving = greater(s2, zero);
        const __m512d factor =
            _mm512_maskz_mov_pd(moving, div(_mm512_xor_pd(fs, sign), pick(moving, sm, one)));
        tx = mul(factor, sx);
        ty = mul(factor, sy);
        tz = mul(factor, sz);
      }
      if constexpr (kH) {
        // Eq. (5): u += v_s dt; reset past u_reset; f_g = -k_g u capped by mu |f_n|.
        ux = add(_mm512_loadu_pd(a.hux + q), mul(dt, sx));
        uy = add(_mm512_loadu_pd(a.huy + q), mul(dt, sy));
        uz = add(_mm512_loadu_pd(a.huz + q), mul(dt, sz));
        __m512d u2 = add(add(mul(ux, ux), mul(uy, uy)), mul(uz, uz));
        const __mmask8 reset = greater(u2, u_reset2);
        ux = pick(reset, zero, ux);
        uy = pick(reset, zero, uy);
        uz = pick(reset, zero, uz);
        u2 = pick(reset, zero, u2);
        const __m512d fg = mul(k_g, _mm512_sqrt_pd(u2));
        const __mmask8 capped = greater(fg, cap);
        const __m512d scale = pick(capped, div(cap, pick(capped, fg, one)), one);
        const __m512d ks = mul(k_g, scale);
        tx = sub(tx, mul(ks, ux));
        ty = sub(ty, mul(ks, uy));
        tz = sub(tz, mul(ks, uz));
      }
      fx = add(fx, tx);
      fy = add(fy, ty);
      fz = add(fz, tz);
      // Torques: tau_i = -d_i w, tau_j = -d_j w with w = r_ij x f_t / (d_i + d_j).
      wx = mul(sub(mul(dy, tz), mul(dz, ty)), inv_dsum);
      wy = mul(sub(mul(dz, tx), mul(dx, tz)), inv_dsum);
      wz = mul(sub(mul(dx, ty), mul(dy, tx)), inv_dsum);
    }
    _mm512_storeu_pd(a.pfx + q, _mm512_maskz_mov_pd(contact, fx));
    _mm512_storeu_pd(a.pfy + q, _mm512_maskz_mov_pd(contact, fy));
    _mm512_storeu_pd(a.pfz + q, _mm512_maskz_mov_pd(contact, fz));
    if constexpr (kF || kH) {
      _mm512_storeu_pd(a.pwx + q, _mm512_maskz_mov_pd(contact, wx));
      _mm512_storeu_pd(a.pwy + q, _mm512_maskz_mov_pd(contact, wy));
      _mm512_storeu_pd(a.pwz + q, _mm512_maskz_mov_pd(contact, wz));
    }
    if constexpr (kH) {  // separated pairs drop their history
      _mm512_storeu_pd(a.hux + q, _mm512_maskz_mov_pd(contact, ux));
      _mm512_storeu_pd(a.huy + q, _mm512_maskz_mov_pd(contact, uy));
      _mm512_storeu_pd(a.huz + q, _mm512_maskz_mov_pd(contact, uz));
    }
    const __m512d overlap = _mm512_maskz_mov_pd(contact, sub(sub(dij, dist), mul(blow_up, dij)));
    worst = pick(greater(overlap, worst), overlap, worst);
  }
  // The last few pairs of a block: the array kernel, same arithmetic.
  const double rest = q < q1 ? pair_kernel<kF, kH, kT, kP>(a, q, q1) : 0.0;
  const double w = _mm512_reduce_max_pd(worst);
  return rest > w ? rest : w;
}

PairKernelFn packed_table(int features) {
  static constexpr PairKernelFn table[16] = {
      pair_kernel_packed<false, false, false, false>, pair_kernel_packed<false, false, false, true>,
      pair_kernel_packed<false, false, true, false>,  pair_kernel_packed<false, false, true, true>,
      pair_kernel_packed<false, true, false, false>,  pair_kernel_packed<false, true, false, true>,
      pair_kernel_packed<false, true, true, false>,   pair_kernel_packed<false, true, true, true>,
      pair_kernel_packed<true, false, false, false>,  pair_kernel_packed<true, false, false, true>,
      pair_kernel_packed<true, false, true, false>,   pair_kernel_packed<true, false, true, true>,
      pair_kernel_packed<true, true, false, false>,   pair_kernel_packed<true, true, false, true>,
      pair_kernel_packed<true, true, true, false>,    pair_kernel_packed<true, true, true, true>};
  return table[features & 15];
}

}  // namespace

PairKernel pair_kernel_avx512(int features) {
  return {packed_table(features), true};
}

}  // namespace grancyl::detail
