// AMX-bf16 linear kernel (compiled with -mamx-tile -mamx-bf16 -mavx512bf16 plus AVX-512): the
// rows are rounded to bf16 into the caller's scratch (round_rows_bf16, shared with AVX512-BF16),
// multiplied in 32-row × 32-output blocks of four fp32 accumulator tiles against weights pre-packed
// as bf16 VNNI pairs, and finished with the fp32 bias, ReLU and max-pool epilogue. Accumulation is
// fp32; only the inputs are bf16.
#include <immintrin.h>

#include <algorithm>

#include "kernels.hpp"

namespace pivot::inference::internal {

namespace {

struct alignas(64) TileConfig {
  std::uint8_t palette = 1;
  std::uint8_t start_row = 0;
  std::uint8_t reserved[14] = {};
  std::uint16_t colsb[16] = {};
  std::uint8_t rows[16] = {};
};

// Tiles 0-3: C (16 × 16 fp32), 4-5: A (16 rows × 32 bf16), 6-7: B (16 pair-rows × 16 × 2 bf16).
void configure_tiles() {
  TileConfig cfg;
  for (int t = 0; t < 8; ++t) {
    cfg.rows[t] = 16;
    cfg.colsb[t] = 64;
  }
  _tile_loadconfig(&cfg);
}

__mmask16 tail_mask(int remaining) {
  if (remaining >= 16) return 0xFFFF;
  if (remaining <= 0) return 0;
  return static_cast<__mmask16>((1u << remaining) - 1u);
}

// Bias, ReLU and store / max-pool of one 16 × 16 staged block at rows r0.., outputs o0...
void epilogue(const LinearArgs& a, const float* stage, int r0, int o0) {
  const PackedLinear& w = *a.w;
  const __mmask16 m = tail_mask(w.out - o0);
  if (m == 0) return;
  const __m512 b = _mm512_load_ps(w.bias.data() + o0);
  const int rows = std::min(16, a.rows - r0);
  for (int r = 0; r < rows; ++r) {
    __m512 v = _mm512_add_ps(_mm512_load_ps(stage + 16 * r), b);
    if (a.relu) v = _mm512_max_ps(v, _mm512_setzero_ps());
    if (a.group == nullptr) {
      _mm512_mask_storeu_ps(a.y + static_cast<std::ptrdiff_t>(r0 + r) * a.ldy + o0, m, v);
    } else {
      float* acc = a.acc + static_cast<std::ptrdiff_t>(a.group[r0 + r]) * a.ldacc + o0;
      _mm512_mask_storeu_ps(acc, m, _mm512_max_ps(_mm512_maskz_loadu_ps(m, acc), v));
    }
  }
}

}  // namespace

void linear_amx(const LinearArgs& a) {
  if (a.rows <= 0) return;
  const PackedLinear& w = *a.w;
  const int kp = w.in_padded_bf16;
  const int k_blocks = kp / 32;
  const int panels = (w.out + 15) / 16;
  std::uint16_t* xa = a.bf16_scratch;
  const int rows_padded = (a.rows + 15) / 16 * 16;
  // Staging area for one C tile, 64-byte aligned, after the bf16 rows.
  std::uintptr_t stage_addr =
      reinterpret_cast<std::uintptr_t>(xa + static_cast<std::size_t>(rows_padded) * kp);
  stage_addr = (stage_addr + 63) & ~static_cast<std::uintptr_t>(63);
  float* stage = reinterpret_cast<float*>(stage_addr);
  round_rows_bf16(a.x, a.rows, w.in, a.ldx, kp, xa);
  configure_tiles();
  const std::size_t a_stride = static_cast<std::size_t>(kp) * 2;
  const std::size_t panel_elems = static_cast<std::size_t>(kp / 2) * 32;
  for (int r0 = 0; r0 < rows_padded; r0 += 32) {
    const bool two_rows = r0 + 16 < rows_padded;
    for (int p0 = 0; p0 < panels; p0 += 2) {
      const bool two_cols = p0 + 1 < panels;
      _tile_zero(0);
      _tile_zero(1);
      _tile_zero(2);
      _tile_zero(3);
      const std::uint16_t* b0 = w.tiles_bf16.data() + static_cast<std::size_t>(p0) * panel_elems;
      const std::uint16_t* b1 = b0 + panel_elems;
      const std::uint16_t* a0 = xa + static_cast<std::size_t>(r0) * kp;
      const std::uint16_t* a1 = a0 + static_cast<std::size_t>(16) * kp;
      for (int kb = 0; kb < k_blocks; ++kb) {
        _tile_loadd(4, a0 + kb * 32, a_stride);
        _tile_loadd(6, b0 + static_cast<std::size_t>(kb) * 16 * 32, 64);
        _tile_dpbf16ps(0, 4, 6);
        if (two_cols) {
          _tile_loadd(7, b1 + static_cast<std::size_t>(kb) * 16 * 32, 64);
          _tile_dpbf16ps(1, 4, 7);
        }
        if (two_rows) {
          _tile_loadd(5, a1 + kb * 32, a_stride);
          _tile_dpbf16ps(2, 5, 6);
          if (two_cols) _tile_dpbf16ps(3, 5, 7);
        }
      }
      _tile_stored(0, stage, 64);
      epilogue(a, stage, r0, p0 * 16);
      if (two_cols) {
        _tile_stored(1, stage, 64);
        epilogue(a, stage, r0, p0 * 16 + 16);
      }
      if (two_rows) {
        _tile_stored(2, stage, 64);
        epilogue(a, stage, r0 + 16, p0 * 16);
        if (two_cols) {
          _tile_stored(3, stage, 64);
          epilogue(a, stage, r0 + 16, p0 * 16 + 16);
        }
      }
    }
  }
  _tile_release();
}

}  // namespace pivot::inference::internal
