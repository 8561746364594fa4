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

}  // namespace
}  // namespace pivot::train
