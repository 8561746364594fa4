// The raster charts of plot.hpp: the font's glyphs pixel for pixel, lines and rings where they
// belong, and the two charts written as PNGs that read back at their size with their content.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "pivot/sim/plot.hpp"
#include "pivot/sim/png.hpp"

namespace pivot::sim {
namespace {

bool is(const RgbImage& img, int x, int y, const Rgb& c) {
  const std::uint8_t* p = &img.pixels[3 * (static_cast<std::size_t>(y) * img.width + x)];
  return p[0] == c[0] && p[1] == c[1] && p[2] == c[2];
}

int count(const RgbImage& img, const Rgb& c) {
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += is(img, x, y, c);
  return n;
}

std::string scratch(const std::string& name) {
  const std::string dir = std::string(PIVOT_TEST_SCRATCH_DIR) + "/plot";
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

const Rgb kRed{255, 0, 0};

TEST(Plot, GlyphsArePixelsOfTheirRows) {
  RgbImage img = blank_image(20, 10);
  EXPECT_EQ(draw_text(img, 1, 1, "L", kRed), 5);
  // L: the left column of 7 and the bottom row of 5 (11 pixels), nothing else.
  EXPECT_EQ(count(img, kRed), 11);
  for (int y = 1; y <= 7; ++y) EXPECT_TRUE(is(img, 1, y, kRed)) << y;
  for (int x = 1; x <= 5; ++x) EXPECT_TRUE(is(img, x, 7, kRed)) << x;
  EXPECT_FALSE(is(img, 2, 6, kRed));
  // At scale 2 each font pixel is a 2 × 2 block.
  RgbImage big = blank_image(20, 20);
  EXPECT_EQ(draw_text(big, 0, 0, "L", kRed, 2), 10);
  EXPECT_EQ(count(big, kRed), 44);
}

TEST(Plot, UnknownCharactersAreQuestionMarksAndWidthsAdd) {
  EXPECT_TRUE(has_glyph('a') && has_glyph('Z') && has_glyph('7') && has_glyph('%'));
  EXPECT_FALSE(has_glyph('@'));
  RgbImage a = blank_image(10, 10), b = blank_image(10, 10);
  draw_text(a, 0, 0, "@", kRed);
  draw_text(b, 0, 0, "?", kRed);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_EQ(text_width("abc"), 17);
  EXPECT_EQ(text_width(""), 0);
  // Every glyph the header names draws something, and distinct letters differ.
  for (char c : std::string(
           "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-.,%()/:;_=+<>'?")) {
    RgbImage g = blank_image(6, 8);
    draw_text(g, 0, 0, std::string(1, c), kRed);
    EXPECT_GT(count(g, kRed), 0) << c;
  }
  RgbImage o = blank_image(6, 8), zero = blank_image(6, 8);
  draw_text(o, 0, 0, "O", kRed);
  draw_text(zero, 0, 0, "0", kRed);
  EXPECT_NE(o.pixels, zero.pixels);
}

TEST(Plot, LinesRectanglesAndRingsAreWhereTheyBelong) {
  RgbImage img = blank_image(50, 50);
  draw_line(img, 5, 10, 44, 10, kRed, 1);
  EXPECT_EQ(count(img, kRed), 40);
  fill_rect(img, -5, -5, 2, 2, kRed);  // clipped to the image
  EXPECT_EQ(count(img, kRed), 49);
  RgbImage ring = blank_image(50, 50);
  draw_circle(ring, 25, 25, 10, kRed, 2);
  EXPECT_TRUE(is(ring, 35, 25, kRed));
  EXPECT_TRUE(is(ring, 25, 16, kRed));
  EXPECT_FALSE(is(ring, 25, 25, kRed));  // hollow
  EXPECT_FALSE(is(ring, 25, 12, kRed));  // outside
}

TEST(Plot, ScatterChartReadsBackWithItsCircles) {
  ScatterChart c;
  c.title = "Figure 8: by object";
  c.x_label = "success ratio";
  c.y_label = "mean ADD (mm)";
  c.x_percent = true;
  c.points = {{"cracker_box", 0.3, 4.0, 0.5}, {"sugar_box", 0.8, 9.5, 0.5}};
  const std::string path = scratch("scatter.png");
  ASSERT_TRUE(plot_scatter(c, path, 400, 300).is_ok());
  RgbaImage back;
  ASSERT_TRUE(read_png(path, back).is_ok());
  EXPECT_EQ(back.width, 400);
  EXPECT_EQ(back.height, 300);
  // Each point's colour is in the image.
  RgbImage rgb{back.width, back.height, {}};
  for (std::size_t i = 0; i < back.pixels.size(); i += 4)
    rgb.pixels.insert(rgb.pixels.end(), &back.pixels[i], &back.pixels[i + 3]);
  EXPECT_GT(count(rgb, series_colour(0)), 50);
  EXPECT_GT(count(rgb, series_colour(1)), 50);

  ScatterChart bad = c;
  bad.points[1].y = NAN;
  const logs::Status s = plot_scatter(bad, path);
  EXPECT_NE(s.message().find("point \"sugar_box\" is not finite"), std::string::npos)
      << s.message();
  EXPECT_NE(plot_scatter(ScatterChart{}, path).message().find("no points"), std::string::npos);
}

TEST(Plot, HistogramsHaveAPanelEachAndCheckTheirBins) {
  HistogramChart h;
  h.title = "Figure 9";
  h.x_label = "ADD (mm)";
  h.bin_width = 1;
  h.series = {{"all", {0.5, 0.25, 0.25, 0}, 4, 1.2}, {"near a wall", {0, 0, 1, 0}, 1, 2.5}};
  const std::string path = scratch("histograms.png");
  ASSERT_TRUE(plot_histograms(h, path, 500, 80).is_ok());
  RgbaImage back;
  ASSERT_TRUE(read_png(path, back).is_ok());
  EXPECT_EQ(back.width, 500);
  EXPECT_EQ(back.height, 40 + 2 * 80 + 50);
  h.series[1].fractions.pop_back();
  EXPECT_NE(plot_histograms(h, path).message().find("\"near a wall\" has 3 bins, not 4"),
            std::string::npos);
}

}  // namespace
}  // namespace pivot::sim
