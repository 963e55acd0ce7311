// AVX-512 candidate search (flags in engine/CMakeLists.txt): eight candidates per step from
// the contiguous cell rows, the survivors compressed into the partner list in order.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // GCC PR 105593, see pair_kernel_avx512.cpp
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>

#include "candidate_scan.hpp"

namespace grancyl::detail {
namespace {

template <bool kP>
std::uint32_t scan(const CandidateScan& s, std::size_t i, std::uint32_t* out) {
  const __m512d xi = _mm512_set1_pd(s.x[i]), yi = _mm512_set1_pd(s.y[i]),
                zi = _mm512_set1_pd(s.z[i]);
  const __m512d di = _mm512_set1_pd(s.d[i]), hg = _mm512_set1_pd(s.half_grow);
  const __m512d sk = _mm512_set1_pd(s.skin);
  const __m512d period = _mm512_set1_pd(s.period), inv_period = _mm512_set1_pd(s.inv_period);
  const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const double* __restrict px = s.x, * __restrict py = s.y, * __restrict pz = s.z, * __restrict pd = s.d;
  std::uint32_t k = 0;
  s.stencil.for_each_row<kP>(i, [&](std::uint32_t a, std::uint32_t b) {
    for (std::uint32_t j = a; j < b; j += 8) {
      const __mmask8 live =
          b - j >= 8 ? __mmask8(0xff) : static_cast<__mmask8>((1u << (b - j)) - 1u);
      const __m512d dx = _mm512_sub_pd(xi, _mm512_maskz_loadu_pd(live, px + j));
      const __m512d dy = _mm512_sub_pd(yi, _mm512_maskz_loadu_pd(live, py + j));
      __m512d dz = _mm512_sub_pd(zi, _mm512_maskz_loadu_pd(live, pz + j));
      if constexpr (kP)
        dz = _mm512_sub_pd(
            dz, _mm512_mul_pd(period,
                              _mm512_roundscale_pd(_mm512_mul_pd(dz, inv_period),
                                                   _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC)));
      const __m512d dj = _mm512_maskz_loadu_pd(live, pd + j);
      const __m512d rc = _mm512_add_pd(_mm512_mul_pd(hg, _mm512_add_pd(di, dj)), sk);
      const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                       _mm512_mul_pd(dz, dz));
      const __mmask8 near = _mm512_mask_cmp_pd_mask(live, r2, _mm512_mul_pd(rc, rc), _CMP_LT_OQ);
      const __m256i idx = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(j)), iota);
      // Compress in a register and store all eight lanes (the memory form is slow on AMD).
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + k),
                          _mm256_maskz_compress_epi32(near, idx));
      k += static_cast<std::uint32_t>(__builtin_popcount(near));
    }
  });
  return k;
}

}  // namespace

OwnerScanFn owner_scan_avx512(bool periodic) {
  return periodic ? scan<true> : scan<false>;
}

}  // namespace grancyl::detail
