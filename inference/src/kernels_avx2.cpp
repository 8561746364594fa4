// AVX2 + FMA kernels (compiled with -mavx2 -mfma): a 6-row × 16-output register-blocked
// micro-kernel over weights packed in 16-wide panels, bias, ReLU and max-pool fused.
#include <immintrin.h>

#include <algorithm>

#include "kernels.hpp"

namespace pivot::inference::internal {

namespace {

constexpr int kMr = 6;
constexpr int kNr = kPanelAvx2;  // 16 outputs: 2 ymm

// Lane mask for the first `remaining` of 8 lanes (all lanes when remaining >= 8).
__m256i tail_mask(int remaining) {
  const int n = std::clamp(remaining, 0, 8);
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), lanes);
}

template <int MR>
inline void micro_kernel(const LinearArgs& a, int r0, int p) {
  const PackedLinear& w = *a.w;
  const int in = w.in;
  const float* wp = w.panels16.data() + static_cast<std::size_t>(p) * in * kNr;
  const float* x = a.x + static_cast<std::ptrdiff_t>(r0) * a.ldx;
  __m256 c[MR][2];
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
    c[r][0] = _mm256_setzero_ps();
    c[r][1] = _mm256_setzero_ps();
  }
  for (int k = 0; k < in; ++k) {
    const float* wk = wp + static_cast<std::size_t>(k) * kNr;
    const __m256 w0 = _mm256_load_ps(wk);
    const __m256 w1 = _mm256_load_ps(wk + 8);
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      const __m256 xb = _mm256_broadcast_ss(x + static_cast<std::ptrdiff_t>(r) * a.ldx + k);
      c[r][0] = _mm256_fmadd_ps(xb, w0, c[r][0]);
      c[r][1] = _mm256_fmadd_ps(xb, w1, c[r][1]);
    }
  }
  // Epilogue as in the AVX-512 kernel: bias, ReLU, store or max (rows of one group reduced first).
  const int o0 = p * kNr;
  const __m256 zero = _mm256_setzero_ps();
#pragma GCC unroll 2
  for (int j = 0; j < 2; ++j) {
    const int remaining = w.out - o0 - 8 * j;
    if (remaining <= 0) continue;
    const __m256i m = tail_mask(remaining);
    const __m256 b = _mm256_load_ps(w.bias.data() + o0 + 8 * j);
    __m256 v[MR];
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      v[r] = _mm256_add_ps(c[r][j], b);
      if (a.relu) v[r] = _mm256_max_ps(v[r], zero);
    }
    if (a.group == nullptr) {
#pragma GCC unroll 8
      for (int r = 0; r < MR; ++r) {
        _mm256_maskstore_ps(a.y + static_cast<std::ptrdiff_t>(r0 + r) * a.ldy + o0 + 8 * j, m,
                            v[r]);
      }
      continue;
    }
    const int* g = a.group + r0;
    __m256 run = v[0];
#pragma GCC unroll 8
    for (int r = 1; r <= MR; ++r) {
      if (r < MR && g[r] == g[r - 1]) {
        run = _mm256_max_ps(run, v[r]);
        continue;
      }
      float* acc = a.acc + static_cast<std::ptrdiff_t>(g[r - 1]) * a.ldacc + o0 + 8 * j;
      _mm256_maskstore_ps(acc, m, _mm256_max_ps(_mm256_maskload_ps(acc, m), run));
      if (r < MR) run = v[r];
    }
  }
}

}  // namespace

void linear_avx2(const LinearArgs& a) {
  const int n_panels = (a.w->out + kNr - 1) / kNr;
  for (int p = 0; p < n_panels; ++p) {
    int r = 0;
    for (; r + kMr <= a.rows; r += kMr) micro_kernel<kMr>(a, r, p);
    switch (a.rows - r) {
      case 5:
        micro_kernel<5>(a, r, p);
        break;
      case 4:
        micro_kernel<4>(a, r, p);
        break;
      case 3:
        micro_kernel<3>(a, r, p);
        break;
      case 2:
        micro_kernel<2>(a, r, p);
        break;
      case 1:
        micro_kernel<1>(a, r, p);
        break;
      default:
        break;
    }
  }
}

void max_pool_avx2(const float* x, int rows, int width, int ldx, const int* group, float* acc,
                   int ldacc) {
  for (int r = 0; r < rows; ++r) {
    const float* xr = x + static_cast<std::ptrdiff_t>(r) * ldx;
    float* m = acc + static_cast<std::ptrdiff_t>(group[r]) * ldacc;
    for (int o = 0; o < width; o += 8) {
      const __m256i k = tail_mask(width - o);
      const __m256 v = _mm256_maskload_ps(xr + o, k);
      const __m256 old = _mm256_maskload_ps(m + o, k);
      _mm256_maskstore_ps(m + o, k, _mm256_max_ps(old, v));
    }
  }
}

void add_relu_avx2(const float* a, const float* b, float* y, int n) {
  for (int i = 0; i < n; i += 8) {
    const __m256i k = tail_mask(n - i);
    const __m256 v = _mm256_add_ps(_mm256_maskload_ps(a + i, k), _mm256_maskload_ps(b + i, k));
    _mm256_maskstore_ps(y + i, k, _mm256_max_ps(v, _mm256_setzero_ps()));
  }
}

}  // namespace pivot::inference::internal
