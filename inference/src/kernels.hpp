// Internal kernel interface: fused linear + bias (+ ReLU) (+ max-pool over neighbour groups) and a
// standalone max-pool, with one implementation per ISA (kernels_<isa>.cpp, each compiled with its
// own -m flags) beside the scalar reference (kernels_ref.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include "pivot/inference/engine.hpp"

namespace pivot::inference::internal {

// 64-byte aligned float/uint16 storage for packed weights and activations.
template <typename T>
struct AlignedAllocator {
  using value_type = T;
  AlignedAllocator() = default;
  template <typename U>
  AlignedAllocator(const AlignedAllocator<U>&) {}
  T* allocate(std::size_t n) {
    return static_cast<T*>(::operator new (n * sizeof(T), std::align_val_t{64}));
  }
  void deallocate(T* p, std::size_t) { ::operator delete (p, std::align_val_t{64}); }
  template <typename U>
  bool operator==(const AlignedAllocator<U>&) const {
    return true;
  }
};
template <typename T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

// Output-panel widths of the packed fp32 layouts.
constexpr int kPanelAvx2 = 16;
constexpr int kPanelAvx512 = 64;

// One linear layer y = W x + b, W [out, in], in every layout a kernel reads.
struct PackedLinear {
  int in = 0;
  int out = 0;
  std::vector<float> weight;  // [out, in] row-major (reference path)
  AlignedVector<float> bias;  // [round_up(out, 64)], zero padded
  // fp32 panels: for panel p of P outputs, in × P values, element (k, j) = W[p*P + j, k] (zero
  // padded past `out`).
  AlignedVector<float> panels16;
  AlignedVector<float> panels64;
  // bf16 (AMX and AVX512-BF16): for each 16-output panel, round_up(in, 32)/2 rows of 16 pairs:
  // element (k/2, j, k%2) = bf16(W[p*16 + j, k]) (zero padded in k and j).
  AlignedVector<std::uint16_t> tiles_bf16;
  int in_padded_bf16 = 0;  // round_up(in, 32)
};

// Builds every layout of W [out, in] (row-major) and b [out] (b may be null: zeros).
PackedLinear pack_linear(const float* weight, const float* bias, int out, int in);

// Fused linear layer over a batch of rows:
//   v[r, o] = sum_k x[r * ldx + k] * W[o, k] + b[o], then ReLU when `relu`; then either
//   y[r * ldy + o] = v (group == nullptr) or acc[group[r] * ldacc + o] = max(acc[...], v).
// Summation runs over k in increasing order for every row, so a row's result does not depend on
// the other rows in the batch (the engine's thread-count independence rests on this).
struct LinearArgs {
  const float* x = nullptr;
  int rows = 0;
  int ldx = 0;
  const PackedLinear* w = nullptr;
  bool relu = true;
  float* y = nullptr;
  int ldy = 0;
  const int* group = nullptr;
  float* acc = nullptr;
  int ldacc = 0;
  // bf16 paths only: scratch of at least bf16_scratch_elems(rows, w->in) uint16 per thread (the
  // engine's workspace provides it).
  std::uint16_t* bf16_scratch = nullptr;
};

struct Kernels {
  // See LinearArgs.
  void (*linear)(const LinearArgs& args);
  // acc[group[r] * ldacc + o] = max(acc[...], x[r * ldx + o]) for r < rows, o < width.
  void (*max_pool)(const float* x, int rows, int width, int ldx, const int* group, float* acc,
                   int ldacc);
  // y[i] = max(a[i] + b[i], 0) for i < n (a layer's input assembled from two precomputed parts).
  void (*add_relu)(const float* a, const float* b, float* y, int n);
};

void linear_ref(const LinearArgs& args);
void max_pool_ref(const float* x, int rows, int width, int ldx, const int* group, float* acc,
                  int ldacc);
void add_relu_ref(const float* a, const float* b, float* y, int n);
void add_relu_avx2(const float* a, const float* b, float* y, int n);
void add_relu_avx512(const float* a, const float* b, float* y, int n);
void linear_avx2(const LinearArgs& args);
void max_pool_avx2(const float* x, int rows, int width, int ldx, const int* group, float* acc,
                   int ldacc);
void linear_avx512(const LinearArgs& args);
void max_pool_avx512(const float* x, int rows, int width, int ldx, const int* group, float* acc,
                     int ldacc);
void linear_avx512bf16(const LinearArgs& args);
void linear_amx(const LinearArgs& args);
// The bf16 paths' input rounding: rows × in fp32 (stride ldx) rounded to nearest even bf16 into
// rows of in_padded (zero padded; rows padded with zero rows to a multiple of 16). Needs
// AVX512-BF16 (kernels_avx512bf16.cpp).
void round_rows_bf16(const float* x, int rows, int in, int ldx, int in_padded, std::uint16_t* dst);

// The kernels of one concrete ISA (not kAuto); the caller checked isa_available.
const Kernels& kernels_for(Isa isa);

// Elements of the bf16 scratch LinearArgs::bf16_scratch needs for `rows` rows of a layer with
// `in` inputs (enough for both bf16 paths).
std::size_t bf16_scratch_elems(int rows, int in);

// Whether the path rounds its inputs to bf16 (AVX512-BF16, AMX).
inline bool is_bf16(Isa isa) { return isa == Isa::kAvx512Bf16 || isa == Isa::kAmx; }

// AVX-512 sampling (sampling_avx512.cpp), identical bit for bit to the scalar functions, for up
// to kSimdSamplingMaxPoints points (ball query also needs k <= that); sampling.cpp dispatches.
constexpr int kSimdSamplingMaxPoints = 4096;
void farthest_point_sample_avx512(const float* xyz, int n, int m, int* out);
void ball_query_avx512(const float* xyz, int n, const int* centroids, int m, float radius, int k,
                       int* out);
// The scalar definitions (sampling.cpp).
void farthest_point_sample_ref(const float* xyz, int n, int m, int* out, float* scratch);
void ball_query_ref(const float* xyz, int n, const int* centroids, int m, float radius, int k,
                    int* out);

// Requests the AMX tile-data permission from Linux once per process; false if refused.
bool amx_permission_granted();

}  // namespace pivot::inference::internal
