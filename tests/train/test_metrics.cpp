// Metrics against counts done by hand, curves against their known shapes, plots read back.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "pivot/sim/png.hpp"
#include "pivot/train/metrics.hpp"

namespace pivot::train {
namespace {

TEST(Metrics, CountsAndRatesByHand) {
  // threshold 0.5: predictions 1 1 0 0 1 0 against labels 1 0 0 1 1 0 → tp 2, fp 1, tn 2, fn 1.
  const std::vector<float> p = {0.9f, 0.6f, 0.4f, 0.2f, 0.5f, 0.1f};
  const std::vector<int> y = {1, 0, 0, 1, 1, 0};
  const BinaryMetrics m = compute_metrics(p, y);
  EXPECT_EQ(m.n, 6);
  EXPECT_EQ(m.tp, 2);
  EXPECT_EQ(m.fp, 1);
  EXPECT_EQ(m.tn, 2);
  EXPECT_EQ(m.fn, 1);
  EXPECT_DOUBLE_EQ(m.accuracy, 4.0 / 6);
  EXPECT_DOUBLE_EQ(m.precision, 2.0 / 3);
  EXPECT_DOUBLE_EQ(m.recall, 2.0 / 3);
  double bce = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    bce -= y[i] ? std::log(static_cast<double>(p[i])) : std::log(1.0 - p[i]);
  EXPECT_NEAR(m.loss, bce / 6, 1e-12);
  EXPECT_THROW((void)compute_metrics({0.5f}, {1, 0}), std::invalid_argument);
}

TEST(Metrics, CurvesOfPerfectAndRandomScores) {
  std::mt19937 rng(3);
  std::vector<float> perfect, random;
  std::vector<int> y;
  for (int i = 0; i < 4000; ++i) {
    const int label = i % 3 == 0;
    y.push_back(label);
    perfect.push_back(label ? 0.6f + 0.4f * (i % 7) / 7 : 0.4f * (i % 5) / 5);
    random.push_back(std::uniform_real_distribution<float>(0, 1)(rng));
  }
  EXPECT_NEAR(area_under(roc_curve(perfect, y)), 1.0, 1e-12);
  EXPECT_NEAR(area_under(roc_curve(random, y)), 0.5, 0.03);
  const std::vector<CurvePoint> pr = pr_curve(perfect, y);
  // Precision stays 1 until recall reaches 1.
  for (const CurvePoint& c : pr) {
    if (c.x < 1.0) {
      EXPECT_DOUBLE_EQ(c.y, 1.0);
    }
  }
  EXPECT_DOUBLE_EQ(pr.back().x, 1.0);
  EXPECT_NEAR(pr.back().y, 1.0 / 3, 1e-3);  // everything predicted positive: the base rate
  // Thresholds decrease along the curve.
  for (std::size_t i = 1; i < pr.size(); ++i) EXPECT_LT(pr[i].threshold, pr[i - 1].threshold);
}

TEST(Metrics, PlotIsAPngWithTheCurveDrawn) {
  const std::string dir = std::string(PIVOT_TEST_SCRATCH_DIR) + "/train";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/diagonal.png";
  const std::vector<CurvePoint> diagonal = {{1, 0, 0}, {0, 1, 1}};
  ASSERT_TRUE(plot_curve(diagonal, path, 256).is_ok());
  sim::RgbaImage img;
  ASSERT_TRUE(sim::read_png(path, img).is_ok());
  ASSERT_EQ(img.width, 256);
  ASSERT_EQ(img.height, 256);
  auto blue = [&](int x, int y) {
    const std::uint8_t* p = &img.pixels[4 * (static_cast<std::size_t>(y) * 256 + x)];
    return p[2] > 150 && p[0] < 100;
  };
  // The diagonal from (0, 0) at the bottom left to (1, 1) at the top right; corners off it white.
  const int margin = 256 / 16;
  const double span = 256 - 2 * margin;
  for (double t = 0.1; t < 0.95; t += 0.1) {
    const int x = static_cast<int>(std::lround(margin + t * span));
    const int yy = static_cast<int>(std::lround(255 - margin - t * span));
    EXPECT_TRUE(blue(x, yy)) << t;
  }
  EXPECT_FALSE(blue(margin + 20, margin + 20));
  EXPECT_FALSE(plot_curve(diagonal, dir + "/no/such/dir/x.png").is_ok());
}

TEST(DynamicsAdd, TranslationAndRotationOfARing) {
  // A ring of radius r about the origin: a pure shift d moves every point by |d|; a turn by θ moves
  // every point by the chord 2 r sin(θ / 2); a prediction equal to the truth leaves nothing.
  const double r = 0.05;
  std::vector<float> ring;
  for (int i = 0; i < 360; ++i) {
    const double a = 2 * M_PI * i / 360;
    ring.insert(ring.end(), {static_cast<float>(r * std::cos(a)),
                             static_cast<float>(r * std::sin(a)), 0.02f * (i % 3)});
  }
  double add = -1;
  ASSERT_TRUE(planar_delta_add(ring, {0.03f, -0.04f, 0.0f}, {0, 0, 0}, &add).is_ok());
  EXPECT_NEAR(add, 0.05, 1e-7);
  ASSERT_TRUE(planar_delta_add(ring, {0.01f, 0.02f, 0.0f}, {0.04f, 0.06f, 0.0f}, &add).is_ok());
  EXPECT_NEAR(add, 0.05, 1e-7);
  const float theta = 0.3f;
  ASSERT_TRUE(planar_delta_add(ring, {0, 0, theta}, {0, 0, 0}, &add).is_ok());
  EXPECT_NEAR(add, 2 * r * std::sin(theta / 2.0), 1e-7);
  ASSERT_TRUE(planar_delta_add(ring, {0, 0, theta}, {0, 0, -theta}, &add).is_ok());
  EXPECT_NEAR(add, 2 * r * std::sin(theta), 1e-7);
  ASSERT_TRUE(planar_delta_add(ring, {0.01f, 0.02f, theta}, {0.01f, 0.02f, theta}, &add).is_ok());
  EXPECT_NEAR(add, 0.0, 1e-9);
  const logs::Status bad = planar_delta_add(std::vector<float>(4, 0.0f), {}, {}, &add);
  EXPECT_NE(bad.message().find("4 floats"), std::string::npos) << bad.message();
  EXPECT_FALSE(planar_delta_add({}, {}, {}, &add).is_ok());
}

TEST(DynamicsAdd, PointsAtTheSubgoalAreCentredAndTurned) {
  // Points around (1, 2, 3) turned by 90° about z (q's columns (0, 1, 0) and (−1, 0, 0)): the
  // offset (0.1, 0, 0) becomes (0, 0.1, 0); z offsets stay.
  const std::vector<float> xyz = {1.1f, 2.0f, 3.0f, 0.9f, 2.0f, 3.0f,
                                  1.0f, 2.0f, 3.2f, 1.0f, 2.0f, 2.8f};
  std::array<float, 12> q{};
  q[4] = 1.0f;
  q[6] = -1.0f;
  const std::vector<float> at = points_at_subgoal(xyz, q);
  ASSERT_EQ(at.size(), xyz.size());
  const float expected[12] = {0, 0.1f, 0, 0, -0.1f, 0, 0, 0, 0.2f, 0, 0, -0.2f};
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(at[i], expected[i], 1e-6) << i;
}

}  // namespace
}  // namespace pivot::train
