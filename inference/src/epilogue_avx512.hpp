// The fp32 epilogue shared by the AVX-512 and AVX512-BF16 micro-kernels (included only by sources
// compiled with AVX-512F): + bias, ReLU, then store, or max into the group's accumulator, for a
// block of MR rows × 64 outputs held in 4 zmm per row.
#pragma once

#include <immintrin.h>

#include "kernels.hpp"

namespace pivot::inference::internal {
namespace {

inline __mmask16 tail_mask(int remaining) {
  if (remaining >= 16) return 0xFFFF;
  if (remaining <= 0) return 0;
  return static_cast<__mmask16>((1u << remaining) - 1u);
}

// Rows [r0, r0 + MR) × outputs [o0, o0 + 64) of c; consecutive rows of one group (the usual case:
// a centroid's neighbours) are reduced in registers first.
template <int MR>
inline void store_block(const LinearArgs& a, __m512 (&c)[MR][4], int r0, int o0) {
  const PackedLinear& w = *a.w;
  const __m512 zero = _mm512_setzero_ps();
#pragma GCC unroll 4
  for (int j = 0; j < 4; ++j) {
    const __mmask16 m = tail_mask(w.out - o0 - 16 * j);
    if (m == 0) continue;
    const __m512 b = _mm512_load_ps(w.bias.data() + o0 + 16 * j);
    __m512 v[MR];
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      v[r] = _mm512_add_ps(c[r][j], b);
      if (a.relu) v[r] = _mm512_max_ps(v[r], zero);
    }
    if (a.group == nullptr) {
#pragma GCC unroll 8
      for (int r = 0; r < MR; ++r) {
        _mm512_mask_storeu_ps(a.y + static_cast<std::ptrdiff_t>(r0 + r) * a.ldy + o0 + 16 * j, m,
                              v[r]);
      }
      continue;
    }
    const int* g = a.group + r0;
    __m512 run = v[0];
#pragma GCC unroll 8
    for (int r = 1; r <= MR; ++r) {
      if (r < MR && g[r] == g[r - 1]) {
        run = _mm512_max_ps(run, v[r]);
        continue;
      }
      float* acc = a.acc + static_cast<std::ptrdiff_t>(g[r - 1]) * a.ldacc + o0 + 16 * j;
      _mm512_mask_storeu_ps(acc, m, _mm512_max_ps(_mm512_maskz_loadu_ps(m, acc), run));
      if (r < MR) run = v[r];
    }
  }
}

}  // namespace
}  // namespace pivot::inference::internal
