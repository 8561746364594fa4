// AVX-512 farthest-point sampling and ball query (compiled with -mavx512f and -ffp-contract=off):
// the same fp32 expressions as sampling.cpp's scalar loops, evaluated 16 points at a time, so the
// indices are identical bit for bit (min, max and compares are exact; no fused multiply-add).
#include <immintrin.h>

#include <limits>

#include "kernels.hpp"

namespace pivot::inference::internal {

namespace {

__mmask16 tail_mask(int remaining) {
  return remaining >= 16 ? static_cast<__mmask16>(0xFFFF)
                         : static_cast<__mmask16>((1u << remaining) - 1u);
}

// Structure-of-arrays copy of n points (n <= kSimdSamplingMaxPoints).
void to_soa(const float* xyz, int n, float* x, float* y, float* z) {
  for (int i = 0; i < n; ++i) {
    x[i] = xyz[3 * i];
    y[i] = xyz[3 * i + 1];
    z[i] = xyz[3 * i + 2];
  }
}

// dx*dx + dy*dy + dz*dz, left to right, as separate multiplies and adds.
inline __m512 squared_distance(const float* x, const float* y, const float* z, int i, __mmask16 m,
                               __m512 px, __m512 py, __m512 pz) {
  const __m512 dx = _mm512_sub_ps(_mm512_maskz_loadu_ps(m, x + i), px);
  const __m512 dy = _mm512_sub_ps(_mm512_maskz_loadu_ps(m, y + i), py);
  const __m512 dz = _mm512_sub_ps(_mm512_maskz_loadu_ps(m, z + i), pz);
  return _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)),
                       _mm512_mul_ps(dz, dz));
}

}  // namespace

void farthest_point_sample_avx512(const float* xyz, int n, int m, int* out) {
  alignas(64) float x[kSimdSamplingMaxPoints], y[kSimdSamplingMaxPoints], z[kSimdSamplingMaxPoints],
      d[kSimdSamplingMaxPoints];
  to_soa(xyz, n, x, y, z);
  for (int i = 0; i < n; ++i) d[i] = std::numeric_limits<float>::infinity();
  int last = 0;
  out[0] = 0;
  for (int s = 1; s < m; ++s) {
    const __m512 px = _mm512_set1_ps(x[last]), py = _mm512_set1_ps(y[last]),
                 pz = _mm512_set1_ps(z[last]);
    __m512 best = _mm512_set1_ps(-1.0f);
    for (int i = 0; i < n; i += 16) {
      const __mmask16 k = tail_mask(n - i);
      const __m512 d2 = squared_distance(x, y, z, i, k, px, py, pz);
      const __m512 dm = _mm512_min_ps(_mm512_maskz_loadu_ps(k, d + i), d2);
      _mm512_mask_storeu_ps(d + i, k, dm);
      best = _mm512_mask_max_ps(best, k, best, dm);
    }
    // The largest distance, then the first index holding it (the scalar loop's strict '>').
    const float best_d2 = _mm512_reduce_max_ps(best);
    const __m512 target = _mm512_set1_ps(best_d2);
    int chosen = 0;
    for (int i = 0; i < n; i += 16) {
      const __mmask16 t = tail_mask(n - i);
      const __mmask16 hit =
          _mm512_mask_cmp_ps_mask(t, _mm512_maskz_loadu_ps(t, d + i), target, _CMP_EQ_OQ);
      if (hit != 0) {
        chosen = i + __builtin_ctz(hit);
        break;
      }
    }
    out[s] = chosen;
    last = chosen;
  }
}

void ball_query_avx512(const float* xyz, int n, const int* centroids, int m, float radius, int k,
                       int* out) {
  alignas(64) float x[kSimdSamplingMaxPoints], y[kSimdSamplingMaxPoints], z[kSimdSamplingMaxPoints];
  alignas(64) int found_idx[kSimdSamplingMaxPoints + 16];
  to_soa(xyz, n, x, y, z);
  const float r2 = radius * radius;
  const __m512 vr2 = _mm512_set1_ps(r2);
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int c = 0; c < m; ++c) {
    const int ci = centroids[c];
    const __m512 px = _mm512_set1_ps(x[ci]), py = _mm512_set1_ps(y[ci]), pz = _mm512_set1_ps(z[ci]);
    int found = 0;
    for (int i = 0; i < n && found < k; i += 16) {
      const __mmask16 t = tail_mask(n - i);
      const __m512 d2 = squared_distance(x, y, z, i, t, px, py, pz);
      const __mmask16 in = _mm512_mask_cmp_ps_mask(t, d2, vr2, _CMP_LE_OQ);
      _mm512_mask_compressstoreu_epi32(found_idx + found, in,
                                       _mm512_add_epi32(lane, _mm512_set1_epi32(i)));
      found += __builtin_popcount(in);
    }
    int* row = out + static_cast<std::ptrdiff_t>(c) * k;
    const int take = found < k ? found : k;
    for (int s = 0; s < take; ++s) row[s] = found_idx[s];
    const int first = take > 0 ? row[0] : ci;
    for (int s = take; s < k; ++s) row[s] = first;
  }
}

}  // namespace pivot::inference::internal
