// Scalar reference kernels, weight packing, and the per-ISA kernel tables.
#include <algorithm>
#include <cstring>

#include "kernels.hpp"

namespace pivot::inference::internal {

namespace {

int round_up(int v, int m) { return (v + m - 1) / m * m; }

std::uint16_t to_bf16(float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, 4);
  // Round to nearest even (weights are finite: validate_weights checked).
  bits += 0x7FFFu + ((bits >> 16) & 1u);
  return static_cast<std::uint16_t>(bits >> 16);
}

void pack_panels(const float* w, int out, int in, int panel, AlignedVector<float>* dst) {
  const int n_panels = round_up(out, panel) / panel;
  dst->assign(static_cast<std::size_t>(n_panels) * in * panel, 0.0f);
  for (int p = 0; p < n_panels; ++p) {
    float* base = dst->data() + static_cast<std::size_t>(p) * in * panel;
    for (int k = 0; k < in; ++k) {
      for (int j = 0; j < panel; ++j) {
        const int o = p * panel + j;
        base[k * panel + j] = o < out ? w[static_cast<std::size_t>(o) * in + k] : 0.0f;
      }
    }
  }
}

}  // namespace

PackedLinear pack_linear(const float* weight, const float* bias, int out, int in) {
  PackedLinear p;
  p.in = in;
  p.out = out;
  p.weight.assign(weight, weight + static_cast<std::size_t>(out) * in);
  p.bias.assign(static_cast<std::size_t>(round_up(out, 64)), 0.0f);
  if (bias != nullptr) std::copy(bias, bias + out, p.bias.begin());
  pack_panels(weight, out, in, kPanelAvx2, &p.panels16);
  pack_panels(weight, out, in, kPanelAvx512, &p.panels64);
  // bf16 VNNI tiles: per 16-output panel, in_padded/2 rows × 16 columns × 2 consecutive k.
  p.in_padded_bf16 = round_up(std::max(in, 1), 32);
  const int n_panels = round_up(out, 16) / 16;
  const int pairs = p.in_padded_bf16 / 2;
  p.tiles_bf16.assign(static_cast<std::size_t>(n_panels) * pairs * 32, 0);
  for (int pn = 0; pn < n_panels; ++pn) {
    std::uint16_t* base = p.tiles_bf16.data() + static_cast<std::size_t>(pn) * pairs * 32;
    for (int k = 0; k < in; ++k) {
      for (int j = 0; j < 16; ++j) {
        const int o = pn * 16 + j;
        if (o < out) base[(k / 2) * 32 + j * 2 + (k % 2)] = to_bf16(weight[o * in + k]);
      }
    }
  }
  return p;
}

void linear_ref(const LinearArgs& a) {
  const PackedLinear& w = *a.w;
  for (int r = 0; r < a.rows; ++r) {
    const float* x = a.x + static_cast<std::ptrdiff_t>(r) * a.ldx;
    for (int o = 0; o < w.out; ++o) {
      const float* wo = w.weight.data() + static_cast<std::size_t>(o) * w.in;
      float s = 0.0f;
      for (int k = 0; k < w.in; ++k) s += x[k] * wo[k];
      float v = s + w.bias[o];
      if (a.relu) v = std::max(v, 0.0f);
      if (a.group == nullptr) {
        a.y[static_cast<std::ptrdiff_t>(r) * a.ldy + o] = v;
      } else {
        float& m = a.acc[static_cast<std::ptrdiff_t>(a.group[r]) * a.ldacc + o];
        m = std::max(m, v);
      }
    }
  }
}

void max_pool_ref(const float* x, int rows, int width, int ldx, const int* group, float* acc,
                  int ldacc) {
  for (int r = 0; r < rows; ++r) {
    float* m = acc + static_cast<std::ptrdiff_t>(group[r]) * ldacc;
    const float* xr = x + static_cast<std::ptrdiff_t>(r) * ldx;
    for (int o = 0; o < width; ++o) m[o] = std::max(m[o], xr[o]);
  }
}

void add_relu_ref(const float* a, const float* b, float* y, int n) {
  for (int i = 0; i < n; ++i) y[i] = std::max(a[i] + b[i], 0.0f);
}

std::size_t bf16_scratch_elems(int rows, int in) {
  // bf16 copy of the rows (padded to 16 rows and 32 inputs) plus a 16 × 16 fp32 staging tile
  // (counted in uint16 units).
  return static_cast<std::size_t>(round_up(std::max(rows, 1), 16)) * round_up(std::max(in, 1), 32) +
         16 * 16 * 2 + 32;
}

const Kernels& kernels_for(Isa isa) {
  static const Kernels ref{linear_ref, max_pool_ref, add_relu_ref};
  static const Kernels avx2{linear_avx2, max_pool_avx2, add_relu_avx2};
  static const Kernels avx512{linear_avx512, max_pool_avx512, add_relu_avx512};
  static const Kernels avx512bf16{linear_avx512bf16, max_pool_avx512, add_relu_avx512};
  static const Kernels amx{linear_amx, max_pool_avx512, add_relu_avx512};
  switch (isa) {
    case Isa::kAvx2:
      return avx2;
    case Isa::kAvx512:
      return avx512;
    case Isa::kAvx512Bf16:
      return avx512bf16;
    case Isa::kAmx:
      return amx;
    default:
      return ref;
  }
}

}  // namespace pivot::inference::internal
