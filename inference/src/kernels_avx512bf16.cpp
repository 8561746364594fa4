// AVX512-BF16 linear kernel (compiled with -mavx512f -mavx512bw -mavx512vl -mavx512bf16): the rows
// are rounded to bf16 into the caller's scratch (the AMX path's rounding, round_rows_bf16), then a
// 6-row × 64-output register-blocked micro-kernel multiplies them with vdpbf16ps against the
// weights' bf16 pair panels (the AMX path's layout: per 16 outputs, one 64-byte row of 16 × 2
// consecutive inputs per pair), accumulating in fp32, and finishes with the fp32 bias, ReLU and
// max-pool epilogue of the AVX-512 kernel. Only the inputs are bf16.
#include <immintrin.h>

#include <algorithm>
#include <cstring>

#include "epilogue_avx512.hpp"
#include "kernels.hpp"

namespace pivot::inference::internal {

namespace {

constexpr int kMr = 6;
constexpr int kNr = 64;  // outputs per micro-kernel: 4 bf16 panels of 16

// Rows [r0, r0 + MR) of the bf16 rows xa (stride kp) × outputs [g * 64, g * 64 + 64).
template <int MR>
inline void micro_kernel(const LinearArgs& a, const std::uint16_t* xa, int r0, int g) {
  const PackedLinear& w = *a.w;
  const int kp = w.in_padded_bf16;
  const int pairs = (w.in + 1) / 2;  // past these, inputs and weights are zero padding
  const std::size_t panel_elems = static_cast<std::size_t>(kp / 2) * 32;
  const int n_panels = (w.out + 15) / 16;
  // The four 16-output panels of this group; past the last panel, panel 0 stands in (its sums
  // are computed and never stored: the epilogue's mask is empty there).
  const std::uint16_t* wp[4];
  for (int j = 0; j < 4; ++j) {
    const int pn = g * 4 + j < n_panels ? g * 4 + j : 0;
    wp[j] = w.tiles_bf16.data() + static_cast<std::size_t>(pn) * panel_elems;
  }
  const std::uint16_t* x = xa + static_cast<std::size_t>(r0) * kp;
  __m512 c[MR][4];
#pragma GCC unroll 8
  for (int r = 0; r < MR; ++r) {
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j) c[r][j] = _mm512_setzero_ps();
  }
  for (int kk = 0; kk < pairs; ++kk) {
    const std::size_t off = static_cast<std::size_t>(kk) * 32;
    const __m512bh w0 = reinterpret_cast<const __m512bh&>(*(wp[0] + off));
    const __m512bh w1 = reinterpret_cast<const __m512bh&>(*(wp[1] + off));
    const __m512bh w2 = reinterpret_cast<const __m512bh&>(*(wp[2] + off));
    const __m512bh w3 = reinterpret_cast<const __m512bh&>(*(wp[3] + off));
#pragma GCC unroll 8
    for (int r = 0; r < MR; ++r) {
      // The pair (x[2kk], x[2kk + 1]) of row r in every 32-bit lane.
      std::int32_t pair;
      std::memcpy(&pair, x + static_cast<std::size_t>(r) * kp + 2 * kk, 4);
      const __m512i xb_i = _mm512_set1_epi32(pair);
      const __m512bh xb = reinterpret_cast<const __m512bh&>(xb_i);
      c[r][0] = _mm512_dpbf16_ps(c[r][0], xb, w0);
      c[r][1] = _mm512_dpbf16_ps(c[r][1], xb, w1);
      c[r][2] = _mm512_dpbf16_ps(c[r][2], xb, w2);
      c[r][3] = _mm512_dpbf16_ps(c[r][3], xb, w3);
    }
  }
  store_block<MR>(a, c, r0, g * kNr);
}

}  // namespace

void round_rows_bf16(const float* x, int rows, int in, int ldx, int in_padded, std::uint16_t* dst) {
  const int rows_padded = (rows + 15) / 16 * 16;
  for (int r = 0; r < rows_padded; ++r) {
    std::uint16_t* d = dst + static_cast<std::ptrdiff_t>(r) * in_padded;
    if (r >= rows) {
      std::memset(d, 0, static_cast<std::size_t>(in_padded) * 2);
      continue;
    }
    const float* s = x + static_cast<std::ptrdiff_t>(r) * ldx;
    for (int k = 0; k < in_padded; k += 16) {
      const __m512 v = _mm512_maskz_loadu_ps(tail_mask(in - k), s + k);
      const __m256bh b = _mm512_cvtneps_pbh(v);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(d + k), reinterpret_cast<const __m256i&>(b));
    }
  }
}

void linear_avx512bf16(const LinearArgs& a) {
  if (a.rows <= 0) return;
  const PackedLinear& w = *a.w;
  std::uint16_t* xa = a.bf16_scratch;
  round_rows_bf16(a.x, a.rows, w.in, a.ldx, w.in_padded_bf16, xa);
  const int n_groups = (w.out + kNr - 1) / kNr;
  for (int g = 0; g < n_groups; ++g) {
    int r = 0;
    for (; r + kMr <= a.rows; r += kMr) micro_kernel<kMr>(a, xa, r, g);
    switch (a.rows - r) {
      case 5:
        micro_kernel<5>(a, xa, r, g);
        break;
      case 4:
        micro_kernel<4>(a, xa, r, g);
        break;
      case 3:
        micro_kernel<3>(a, xa, r, g);
        break;
      case 2:
        micro_kernel<2>(a, xa, r, g);
        break;
      case 1:
        micro_kernel<1>(a, xa, r, g);
        break;
      default:
        break;
    }
  }
}

}  // namespace pivot::inference::internal
