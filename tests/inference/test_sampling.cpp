// Farthest-point sampling and ball query against the literal definitions in scenes.hpp, on random
// clouds, clouds with exact ties, and a hand-worked example.
#include <gtest/gtest.h>

#include <cmath>

#include "kernels.hpp"
#include "pivot/inference/sampling.hpp"
#include "scenes.hpp"

namespace pivot::inference {
namespace {

using testing::naive_ball;
using testing::naive_fps;

std::vector<float> random_cloud(int n, std::uint64_t seed, float scale) {
  std::mt19937 rng(static_cast<std::uint32_t>(seed));
  std::uniform_real_distribution<float> u(-scale, scale);
  std::vector<float> xyz(3 * n);
  for (float& v : xyz) v = u(rng);
  return xyz;
}

TEST(Sampling, HandWorkedLine) {
  // Points on the x axis at 0, 1, 3, 7, 8: FPS from 0 takes 8 (farthest), then 3 (distance 3 to
  // both ends beats 1's 1 and 7's 1), then 1 and 7 tie at distance 1 (squared 1 / 1): 1 wins.
  const std::vector<float> xyz = {0, 0, 0, 1, 0, 0, 3, 0, 0, 7, 0, 0, 8, 0, 0};
  int out[5];
  farthest_point_sample(xyz.data(), 5, 5, out);
  EXPECT_EQ(std::vector<int>(out, out + 5), (std::vector<int>{0, 4, 2, 1, 3}));
  // Ball of radius 1 around point 3 (x = 7): 7 and 8; padded with the first (7 = index 3).
  const int centre = 3;
  int nb[4];
  ball_query(xyz.data(), 5, &centre, 1, 1.0f, 4, nb);
  EXPECT_EQ(std::vector<int>(nb, nb + 4), (std::vector<int>{3, 4, 3, 3}));
}

TEST(Sampling, FpsMatchesDefinitionOnRandomClouds) {
  for (int seed = 1; seed <= 6; ++seed) {
    const int n = 50 + 37 * seed;
    const std::vector<float> xyz = random_cloud(n, seed, 0.2f);
    for (int m : {1, 2, 17, n / 2, n}) {
      std::vector<int> out(m);
      farthest_point_sample(xyz.data(), n, m, out.data());
      EXPECT_EQ(out, naive_fps(xyz, m)) << "n " << n << " m " << m;
    }
  }
}

TEST(Sampling, FpsTiesGoToTheLowestIndex) {
  // A 4 × 4 × 2 integer grid (many exact distance ties) with every point repeated twice.
  std::vector<float> xyz;
  for (int rep = 0; rep < 2; ++rep) {
    for (int i = 0; i < 32; ++i) {
      xyz.insert(xyz.end(), {float(i % 4) * 0.01f, float((i / 4) % 4) * 0.01f, float(i / 16)});
    }
  }
  const int n = 64;
  std::vector<int> out(n);
  farthest_point_sample(xyz.data(), n, n, out.data());
  EXPECT_EQ(out, naive_fps(xyz, n));
  // Ties prefer the lower copy, so the first 32 samples are the distinct points 0..31; then every
  // distance is 0 and the lowest index, 0, wins again.
  for (int i = 0; i < 32; ++i) EXPECT_LT(out[i], 32);
  EXPECT_EQ(out[32], 0);
}

TEST(Sampling, BallQueryMatchesDefinition) {
  for (int seed = 1; seed <= 6; ++seed) {
    const int n = 300;
    const std::vector<float> xyz = random_cloud(n, 100 + seed, 0.2f);
    std::vector<int> centres(40);
    farthest_point_sample(xyz.data(), n, 40, centres.data());
    for (float radius : {0.0f, 0.03f, 0.08f, 0.2f, 1.0f}) {
      for (int k : {1, 5, 32}) {
        std::vector<int> out(40 * k);
        ball_query(xyz.data(), n, centres.data(), 40, radius, k, out.data());
        EXPECT_EQ(out, naive_ball(xyz, centres, radius, k)) << "r " << radius << " k " << k;
      }
    }
  }
}

TEST(Sampling, BallQueryBoundaryIsInclusive) {
  // A point exactly at the radius (in fp32 squared distance) is inside.
  const std::vector<float> xyz = {0, 0, 0, 0.5f, 0, 0, 0.5000001f, 0, 0};
  const int centre = 0;
  int nb[3];
  ball_query(xyz.data(), 3, &centre, 1, 0.5f, 3, nb);
  EXPECT_EQ(std::vector<int>(nb, nb + 3), (std::vector<int>{0, 1, 0}));
}

TEST(Sampling, ScalarAndAvx512PathsAgreeBitForBit) {
  if (!isa_available(Isa::kAvx512)) GTEST_SKIP() << "no AVX-512 on this CPU";
  for (int seed = 1; seed <= 8; ++seed) {
    const int n = 1 + 61 * seed;  // lengths off the vector width
    std::vector<float> xyz = random_cloud(n, 500 + seed, 0.1f);
    if (seed % 2 == 0) {  // exact ties: snap to a 1 cm grid
      for (float& v : xyz) v = std::round(v * 100.0f) / 100.0f;
    }
    const int m = std::min(n, 40);
    std::vector<int> a(m), b(m);
    std::vector<float> scratch(n);
    internal::farthest_point_sample_ref(xyz.data(), n, m, a.data(), scratch.data());
    internal::farthest_point_sample_avx512(xyz.data(), n, m, b.data());
    EXPECT_EQ(a, b) << "fps n " << n;
    for (float r : {0.01f, 0.05f, 0.3f}) {
      for (int k : {1, 16, 17, 40}) {
        std::vector<int> ra(m * k), rb(m * k);
        internal::ball_query_ref(xyz.data(), n, a.data(), m, r, k, ra.data());
        internal::ball_query_avx512(xyz.data(), n, a.data(), m, r, k, rb.data());
        EXPECT_EQ(ra, rb) << "ball n " << n << " r " << r << " k " << k;
      }
    }
  }
}

}  // namespace
}  // namespace pivot::inference
