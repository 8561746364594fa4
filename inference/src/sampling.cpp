// Farthest-point sampling and ball query (docs/inference.md, "Sampling and grouping").
#include "pivot/inference/sampling.hpp"

#include <cassert>
#include <limits>
#include <vector>

#include "kernels.hpp"

namespace pivot::inference {

namespace {

// Squared distance in the contract's exact order of evaluation.
inline float squared_distance(const float* a, const float* b) {
  const float dx = a[0] - b[0];
  const float dy = a[1] - b[1];
  const float dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace

namespace internal {

void farthest_point_sample_ref(const float* xyz, int n, int m, int* out, float* scratch) {
  assert(n >= 1 && m >= 1 && m <= n);
  float* min_d2 = scratch;
  for (int i = 0; i < n; ++i) min_d2[i] = std::numeric_limits<float>::infinity();
  int last = 0;
  out[0] = 0;
  for (int s = 1; s < m; ++s) {
    // Update each point's distance to its nearest chosen sample, and track the farthest point;
    // strict '>' keeps the lowest index on ties.
    const float* p_last = xyz + 3 * last;
    float best_d2 = -1.0f;
    int best = 0;
    for (int i = 0; i < n; ++i) {
      const float d2 = squared_distance(xyz + 3 * i, p_last);
      if (d2 < min_d2[i]) min_d2[i] = d2;
      if (min_d2[i] > best_d2) {
        best_d2 = min_d2[i];
        best = i;
      }
    }
    out[s] = best;
    last = best;
  }
}

void ball_query_ref(const float* xyz, int n, const int* centroids, int m, float radius, int k,
                    int* out);

}  // namespace internal

namespace {
bool use_simd_sampling() {
  static const bool avx512 = isa_available(Isa::kAvx512);
  return avx512;
}
}  // namespace

void farthest_point_sample(const float* xyz, int n, int m, int* out, float* scratch) {
  if (use_simd_sampling() && n <= internal::kSimdSamplingMaxPoints) {
    internal::farthest_point_sample_avx512(xyz, n, m, out);
  } else {
    internal::farthest_point_sample_ref(xyz, n, m, out, scratch);
  }
}

void farthest_point_sample(const float* xyz, int n, int m, int* out) {
  if (use_simd_sampling() && n <= internal::kSimdSamplingMaxPoints) {
    internal::farthest_point_sample_avx512(xyz, n, m, out);
    return;
  }
  constexpr int kStack = 4096;
  if (n <= kStack) {
    float scratch[kStack];
    internal::farthest_point_sample_ref(xyz, n, m, out, scratch);
  } else {
    std::vector<float> scratch(static_cast<std::size_t>(n));
    internal::farthest_point_sample_ref(xyz, n, m, out, scratch.data());
  }
}

void ball_query(const float* xyz, int n, const int* centroids, int m, float radius, int k,
                int* out) {
  if (use_simd_sampling() && n <= internal::kSimdSamplingMaxPoints &&
      k <= internal::kSimdSamplingMaxPoints) {
    internal::ball_query_avx512(xyz, n, centroids, m, radius, k, out);
  } else {
    internal::ball_query_ref(xyz, n, centroids, m, radius, k, out);
  }
}

void internal::ball_query_ref(const float* xyz, int n, const int* centroids, int m, float radius,
                              int k, int* out) {
  assert(n >= 1 && k >= 1);
  const float r2 = radius * radius;
  for (int c = 0; c < m; ++c) {
    assert(centroids[c] >= 0 && centroids[c] < n);
    const float* p_c = xyz + 3 * centroids[c];
    int* row = out + static_cast<std::ptrdiff_t>(c) * k;
    int found = 0;
    for (int j = 0; j < n && found < k; ++j) {
      if (squared_distance(xyz + 3 * j, p_c) <= r2) row[found++] = j;
    }
    // The centroid itself is within any radius >= 0, so found >= 1 unless radius is negative/NaN.
    const int first = found > 0 ? row[0] : centroids[c];
    for (int s = found; s < k; ++s) row[s] = first;
  }
}

}  // namespace pivot::inference
