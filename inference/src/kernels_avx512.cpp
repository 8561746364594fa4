// AVX-512F kernels (compiled with -mavx512f -mavx512bw -mavx512vl): a 6-row × 64-output
// register-blocked micro-kernel over weights packed in 64-wide panels, bias, ReLU and the max-pool
// over neighbour groups fused into its epilogue (epilogue_avx512.hpp).
#include <immintrin.h>

#include <algorithm>

#include "epilogue_avx512.hpp"
#include "kernels.hpp"

namespace pivot::inference::internal {

namespace {

constexpr int kMr = 6;
constexpr int kNr = kPanelAvx512;  // 64 outputs: 4 zmm

// Rows [r0, r0 + MR) × outputs [p * 64, p * 64 + 64) of one layer.
template <int MR>
inline void micro_kernel(const LinearArgs& a, int r0, int p) {
  const PackedLinear& w = *a.w;
  const int in = w.in;
  const float* wp = w.panels64.data() + static_cast<std::size_t>(p) * in * kNr;
  const float* x = a.x + static_cast<std::ptrdiff_t>(r0) * a.ldx;
  __m512 c[MR][4];
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j) c[r][j] = _mm512_setzero_ps();
  }
  for (int k = 0; k < in; ++k) {
    const float* wk = wp + static_cast<std::size_t>(k) * kNr;
    const __m512 w0 = _mm512_load_ps(wk);
    const __m512 w1 = _mm512_load_ps(wk + 16);
    const __m512 w2 = _mm512_load_ps(wk + 32);
    const __m512 w3 = _mm512_load_ps(wk + 48);
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      const __m512 xb = _mm512_set1_ps(x[static_cast<std::ptrdiff_t>(r) * a.ldx + k]);
      c[r][0] = _mm512_fmadd_ps(xb, w0, c[r][0]);
      c[r][1] = _mm512_fmadd_ps(xb, w1, c[r][1]);
      c[r][2] = _mm512_fmadd_ps(xb, w2, c[r][2]);
      c[r][3] = _mm512_fmadd_ps(xb, w3, c[r][3]);
    }
  }
  store_block<MR>(a, c, r0, p * kNr);
}

}  // namespace

void linear_avx512(const LinearArgs& a) {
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

void max_pool_avx512(const float* x, int rows, int width, int ldx, const int* group, float* acc,
                     int ldacc) {
  for (int r = 0; r < rows; ++r) {
    const float* xr = x + static_cast<std::ptrdiff_t>(r) * ldx;
    float* m = acc + static_cast<std::ptrdiff_t>(group[r]) * ldacc;
    for (int o = 0; o < width; o += 16) {
      const __mmask16 k = tail_mask(width - o);
      const __m512 v = _mm512_maskz_loadu_ps(k, xr + o);
      const __m512 old = _mm512_maskz_loadu_ps(k, m + o);
      _mm512_mask_storeu_ps(m + o, k, _mm512_max_ps(old, v));
    }
  }
}

void add_relu_avx512(const float* a, const float* b, float* y, int n) {
  for (int i = 0; i < n; i += 16) {
    const __mmask16 k = tail_mask(n - i);
    const __m512 v =
        _mm512_add_ps(_mm512_maskz_loadu_ps(k, a + i), _mm512_maskz_loadu_ps(k, b + i));
    _mm512_mask_storeu_ps(y + i, k, _mm512_max_ps(v, _mm512_setzero_ps()));
  }
}

}  // namespace pivot::inference::internal
