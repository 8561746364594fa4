// Small raster charts for reports, drawn into an RgbImage (png.hpp) with nothing but this code:
// lines, rectangles, circles and text in a built-in 5 × 7 pixel font, and the two charts the
// data-generation statistics need (docs/datagen.md): a labelled scatter of circles whose area
// shows a share (the appendix's Figure 8) and stacked histograms (Figure 9). Coordinates are
// pixels, x to the right, y down, (0, 0) the top-left pixel; drawing outside the image is clipped.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "pivot/logs/status.hpp"
#include "pivot/sim/png.hpp"

namespace pivot::sim {

using Rgb = std::array<std::uint8_t, 3>;

// A white image of the given size (both positive, else std::invalid_argument).
[[nodiscard]] RgbImage blank_image(int width, int height);

// A line from (x0, y0) to (x1, y1), `thickness` pixels square brush, sampled at every pixel step.
void draw_line(RgbImage& image, double x0, double y0, double x1, double y1, const Rgb& colour,
               int thickness = 1);
// Every pixel with x0 <= x <= x1 and y0 <= y <= y1.
void fill_rect(RgbImage& image, int x0, int y0, int x1, int y1, const Rgb& colour);
// A ring of the given radius and thickness around (cx, cy) (a filled disc when thickness >= r).
void draw_circle(RgbImage& image, double cx, double cy, double radius, const Rgb& colour,
                 int thickness = 2);

// The font's cell: 5 × 7 pixels of glyph plus one column of spacing, at scale 1.
inline constexpr int kGlyphWidth = 5, kGlyphHeight = 7, kGlyphAdvance = 6;
// Draws ASCII text with its top-left corner at (x, y), each font pixel `scale` × `scale` image
// pixels. Letters, digits, space and - . , % ( ) / : ; _ = + < > ' ? have glyphs; anything else is
// drawn as '?'. Returns the width drawn, text_width(text, scale).
int draw_text(RgbImage& image, int x, int y, std::string_view text, const Rgb& colour,
              int scale = 1);
[[nodiscard]] int text_width(std::string_view text, int scale = 1);
// Whether the font has a glyph for c (else draw_text draws '?').
[[nodiscard]] bool has_glyph(char c);

// A colour per series index, distinct for the first ten.
[[nodiscard]] Rgb series_colour(int index);

// One circle of a scatter chart: its centre in data units, and the share (0..1] its area shows.
struct ScatterPoint {
  std::string label;
  double x = 0, y = 0;
  double share = 1;
};
struct ScatterChart {
  std::string title, x_label, y_label;
  double x_min = 0, x_max = 1;  // data range of the axes; y_max <= y_min: from the points
  double y_min = 0, y_max = 0;
  bool x_percent = false;   // tick labels as percentages of x
  double full_radius = 40;  // pixels: the radius of a circle of share 1
  std::vector<ScatterPoint> points;
};
// Axes with ticks and labels, one ring per point (area ∝ share, centre dot) labelled with its
// name (moved up or down, 10 pixels at a time, off labels already drawn), written as a PNG. Errors: no points, a non-finite value, the PNG writer's.
[[nodiscard]] logs::Status plot_scatter(const ScatterChart& chart, const std::string& path,
                                        int width = 720, int height = 540);

// Histograms on a shared x axis, one panel per series, stacked top to bottom.
struct HistogramSeries {
  std::string label;
  std::vector<double> fractions;  // per bin, the share of the series' values in it
  long count = 0;                 // how many values it was made from (printed beside the label)
  double mean = 0;                // printed beside the label, in x units
};
struct HistogramChart {
  std::string title, x_label;
  double bin_width = 1;  // x units per bin; bins start at x = 0
  std::vector<HistogramSeries> series;
};
// Errors: no series, series of different bin counts or none, a non-finite fraction, the PNG
// writer's.
[[nodiscard]] logs::Status plot_histograms(const HistogramChart& chart, const std::string& path,
                                           int width = 720, int panel_height = 90);

}  // namespace pivot::sim
