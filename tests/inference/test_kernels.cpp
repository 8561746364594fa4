// Every available SIMD kernel against the scalar reference, over row, input and output counts
// around each path's vector width (0 … 2W+1) and its register block, with and without ReLU, storing
// and max-pooling into groups. The bf16 paths (AVX512-BF16, AMX) are compared with the reference
// run on bf16-rounded inputs and weights (rounded here, independently of the engine), so both
// sides are exact fp32 sums of the same products and the fp32 error bound applies; and with the
// reference on the unrounded values, within the bound that rounding both factors to bf16 allows.
// A path this CPU lacks reports its tests skipped.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <random>

#include "kernels.hpp"

namespace pivot::inference::internal {
namespace {

float bf16_round(float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, 4);
  bits = (bits + 0x7FFFu + ((bits >> 16) & 1u)) & 0xFFFF0000u;
  float r;
  std::memcpy(&r, &bits, 4);
  return r;
}

struct Case {
  int rows, in, out;
  bool relu, pool;
};

// Runs one case on `isa` and on the reference; checks every output within the fp32 dot-product
// bound 2 * in * eps * (sum |x w| + |b|) (plus a tiny absolute floor). A bf16 path is also checked
// against the reference on the unrounded values: each of x and w rounds to nearest bf16 (8
// significant bits, relative error <= 2^-8), so each product moves by at most
// (2 * 2^-8 + 2^-16) |x w|, and the sum by that times sum |x w|, plus the fp32 bound.
void check_case(Isa isa, const Case& c, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const int ldx = c.in + 3;  // a row stride that is not the width
  std::vector<float> x(static_cast<std::size_t>(std::max(c.rows, 1)) * ldx);
  std::vector<float> w(static_cast<std::size_t>(c.out) * c.in), b(c.out);
  for (float& v : x) v = u(rng);
  for (float& v : w) v = u(rng);
  for (float& v : b) v = 0.5f * u(rng);
  std::vector<float> xr = x, wr = w;
  const bool bf16 = is_bf16(isa);
  if (bf16) {
    for (float& v : xr) v = bf16_round(v);
    for (float& v : wr) v = bf16_round(v);
  }
  const PackedLinear packed = pack_linear(w.data(), b.data(), c.out, c.in);
  const PackedLinear packed_r = pack_linear(wr.data(), b.data(), c.out, c.in);
  // Even row counts: runs of 4 consecutive rows per group (a centroid's neighbours, reduced in
  // registers by the SIMD epilogues); odd: scattered groups.
  const bool runs = c.rows % 2 == 0;
  const int groups = runs ? std::max(1, (c.rows + 3) / 4) : std::max(1, c.rows / 3);
  std::vector<int> group(std::max(c.rows, 1));
  for (int r = 0; r < c.rows; ++r) group[r] = runs ? r / 4 : (r * 7) % groups;
  const int ld = c.out + 1;
  std::vector<float> y(static_cast<std::size_t>(std::max(c.rows, groups)) * ld + 1, -7.0f);
  if (c.pool) {  // pooled accumulators start from a value some outputs exceed and some do not
    for (float& v : y) v = 0.25f;
  }
  std::vector<float> y_ref = y, y_fp32 = y;
  std::vector<std::uint16_t> scratch(bf16_scratch_elems(c.rows, c.in));
  LinearArgs a;
  a.x = x.data();
  a.rows = c.rows;
  a.ldx = ldx;
  a.w = &packed;
  a.relu = c.relu;
  a.bf16_scratch = scratch.data();
  if (c.pool) {
    a.group = group.data();
    a.acc = y.data();
    a.ldacc = ld;
  } else {
    a.y = y.data();
    a.ldy = ld;
  }
  LinearArgs ar = a;
  ar.x = xr.data();
  ar.w = &packed_r;
  if (c.pool) {
    ar.acc = y_ref.data();
  } else {
    ar.y = y_ref.data();
  }
  LinearArgs af = a;  // the reference on the unrounded values
  if (c.pool) {
    af.acc = y_fp32.data();
  } else {
    af.y = y_fp32.data();
  }
  kernels_for(isa).linear(a);
  linear_ref(ar);
  linear_ref(af);
  // Bound per output from the magnitudes of its products.
  double sum_rel = 0.0;
  int n_rel = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const int row_or_group = static_cast<int>(i) / ld, o = static_cast<int>(i) % ld;
    double mag = 1e-6, mag_fp32 = 1e-6, products_fp32 = 0;
    if (o < c.out) {
      for (int r = 0; r < c.rows; ++r) {
        if (c.pool ? group[r] != row_or_group : r != row_or_group) continue;
        double s = std::fabs(b[o]), s_fp32 = 0;
        for (int k = 0; k < c.in; ++k) {
          s += std::fabs(xr[r * ldx + k] * wr[o * c.in + k]);
          s_fp32 += std::fabs(x[r * ldx + k] * w[o * c.in + k]);
        }
        mag = std::max(mag, s);
        mag_fp32 = std::max(mag_fp32, s_fp32 + std::fabs(b[o]));
        products_fp32 = std::max(products_fp32, s_fp32);
      }
    }
    const double tol = 2.0 * (c.in + 1) * FLT_EPSILON * mag + 1e-7;
    ASSERT_NEAR(y[i], y_ref[i], tol)
        << isa_name(isa) << " rows " << c.rows << " in " << c.in << " out " << c.out << " relu "
        << c.relu << " pool " << c.pool << " at " << i;
    if (bf16) {
      const double tol_bf16 = (std::ldexp(2.0, -8) + std::ldexp(1.0, -16)) * products_fp32 +
                              2.0 * (c.in + 1) * FLT_EPSILON * (mag + mag_fp32) + 1e-7;
      ASSERT_NEAR(y[i], y_fp32[i], tol_bf16)
          << isa_name(isa) << " against fp32: rows " << c.rows << " in " << c.in << " out " << c.out
          << " relu " << c.relu << " pool " << c.pool << " at " << i;
    }
    if (mag > 1e-3) {
      sum_rel += std::fabs(y[i] - y_ref[i]) / mag;
      ++n_rel;
    }
  }
  // Typical error: rounding-order differences only, ~1e-7 of the products' magnitude.
  if (n_rel > 0) {
    EXPECT_LT(sum_rel / n_rel, 1e-6) << isa_name(isa) << " mean relative error";
  }
}

// Outputs per fp32 vector register, and inputs per register of the path's input type (a bf16
// vector holds 32 inputs, as 16 pairs).
int vector_width(Isa isa) { return isa == Isa::kAvx2 ? 8 : 16; }
int input_width(Isa isa) { return is_bf16(isa) ? 32 : vector_width(isa); }

// The SIMD paths, one instance each; a path this CPU cannot run is skipped, saying so.
class SimdKernels : public ::testing::TestWithParam<Isa> {
 protected:
  void SetUp() override {
    if (!isa_available(GetParam()))
      GTEST_SKIP() << isa_name(GetParam()) << " is not available on this CPU";
  }
};

INSTANTIATE_TEST_SUITE_P(Isa, SimdKernels,
                         ::testing::Values(Isa::kAvx2, Isa::kAvx512, Isa::kAvx512Bf16, Isa::kAmx),
                         [](const ::testing::TestParamInfo<Isa>& i) {
                           return std::string(isa_name(i.param));
                         });

TEST(Kernels, ReferenceIsTheDefinition) {
  // y = relu(W x + b) on a 2 × 3 example worked by hand.
  const float w[6] = {1, 2, 3, -1, -2, -3};
  const float b[2] = {0.5f, 0.25f};
  const float x[3] = {1, 1, 1};
  const PackedLinear p = pack_linear(w, b, 2, 3);
  float y[2] = {0, 0};
  LinearArgs a;
  a.x = x;
  a.rows = 1;
  a.ldx = 3;
  a.w = &p;
  a.y = y;
  a.ldy = 2;
  linear_ref(a);
  EXPECT_EQ(y[0], 6.5f);
  EXPECT_EQ(y[1], 0.0f);
  a.relu = false;
  linear_ref(a);
  EXPECT_EQ(y[1], -5.75f);
}

TEST_P(SimdKernels, LinearAroundTheVectorWidth) {
  const Isa isa = GetParam();
  std::mt19937 rng(7);
  const int W = vector_width(isa), Wi = input_width(isa);
  for (int rows = 0; rows <= 2 * W + 1; ++rows) {
    for (int out : {1, 3, W - 1, W, W + 1, 2 * W + 1}) {
      for (int in : {1, 2, W + 1, 33}) {
        check_case(isa, {rows, in, out, rows % 2 == 0, false}, rng);
        check_case(isa, {rows, in, out, true, true}, rng);
      }
    }
  }
  for (int out = 0; out <= 2 * W + 1; ++out) check_case(isa, {7, 5, out, true, false}, rng);
  for (int in = 1; in <= 2 * Wi + 1; ++in) check_case(isa, {13, in, 19, false, false}, rng);
  // The 64-output panel of the AVX-512 kernels, the AMX 32-row × 32-output block, and layer sizes
  // used.
  for (int out : {63, 64, 65, 127, 129}) check_case(isa, {37, 64, out, true, false}, rng);
  for (int rows : {31, 32, 33, 96}) check_case(isa, {rows, 131, 128, true, true}, rng);
  check_case(isa, {40, 259, 256, true, false}, rng);
}

TEST_P(SimdKernels, MaxPoolAroundTheVectorWidth) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const Isa isa = GetParam();
  const int W = vector_width(isa);
  for (int rows = 0; rows <= 2 * W + 1; ++rows) {
    for (int width = 0; width <= 2 * W + 1; ++width) {
      const int ldx = width + 2, groups = 3, ldacc = width + 1;
      std::vector<float> x(static_cast<std::size_t>(rows) * ldx + 1);
      for (float& v : x) v = u(rng);
      std::vector<int> group(rows + 1);
      for (int r = 0; r < rows; ++r) group[r] = (r * 5) % groups;
      std::vector<float> acc(groups * ldacc, 0.1f), acc_ref = acc;
      kernels_for(isa).max_pool(x.data(), rows, width, ldx, group.data(), acc.data(), ldacc);
      max_pool_ref(x.data(), rows, width, ldx, group.data(), acc_ref.data(), ldacc);
      ASSERT_EQ(acc, acc_ref) << isa_name(isa) << " rows " << rows << " width " << width;
    }
  }
}

TEST_P(SimdKernels, AddReluAroundTheVectorWidth) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const Isa isa = GetParam();
  const int W = vector_width(isa);
  for (int n = 0; n <= 2 * W + 1; ++n) {
    std::vector<float> a(n + 1), b(n + 1);
    for (float& v : a) v = u(rng);
    for (float& v : b) v = u(rng);
    std::vector<float> y(n + 1, 9.0f), y_ref = y;
    kernels_for(isa).add_relu(a.data(), b.data(), y.data(), n);
    add_relu_ref(a.data(), b.data(), y_ref.data(), n);
    ASSERT_EQ(y, y_ref) << isa_name(isa) << " n " << n;  // one rounding each: exact
    EXPECT_EQ(y[n], 9.0f) << "wrote past n";
  }
  // In place (the engine adds into its own buffer).
  std::vector<float> a = {-1.0f, 0.5f, 2.0f}, b = {0.25f, 0.25f, -3.0f};
  kernels_for(isa).add_relu(a.data(), b.data(), a.data(), 3);
  EXPECT_EQ(a, (std::vector<float>{0.0f, 0.75f, 0.0f}));
}

TEST(Bf16, RowsRoundToNearestEvenAndPad) {
  if (!isa_available(Isa::kAvx512Bf16)) GTEST_SKIP() << "avx512bf16 is not available on this CPU";
  // Ties go to the even bf16 (0x3F80'8000 down, 0x3F81'8000 up); others to the nearest.
  const std::uint32_t bits[] = {0x3F808000u, 0x3F818000u, 0x3F807FFFu, 0xBF808001u,
                                0x00000000u, 0x80000000u, 0x7F7F0000u, 0x3E000001u};
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> u(-4.0f, 4.0f);
  for (int in : {1, 8, 15, 16, 17, 31, 32, 33, 40}) {
    const int rows = 3, ldx = in + 5, kp = (in + 31) / 32 * 32;
    std::vector<float> x(static_cast<std::size_t>(rows) * ldx, 1e30f);  // past `in`: not read
    for (int r = 0; r < rows; ++r) {
      for (int k = 0; k < in; ++k) {
        const int i = r * in + k;
        if (i < 8) {
          std::memcpy(&x[r * ldx + k], &bits[i], 4);
        } else {
          x[r * ldx + k] = u(rng);
        }
      }
    }
    std::vector<std::uint16_t> dst(16 * kp, 0xFFFF);
    round_rows_bf16(x.data(), rows, in, ldx, kp, dst.data());
    for (int r = 0; r < 16; ++r) {
      for (int k = 0; k < kp; ++k) {
        std::uint16_t want = 0;
        if (r < rows && k < in) {
          const float v = bf16_round(x[r * ldx + k]);
          std::uint32_t b;
          std::memcpy(&b, &v, 4);
          want = static_cast<std::uint16_t>(b >> 16);
        }
        ASSERT_EQ(dst[r * kp + k], want) << "in " << in << " row " << r << " k " << k;
      }
    }
  }
}

}  // namespace
}  // namespace pivot::inference::internal
