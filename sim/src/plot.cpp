#include "pivot/sim/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "plot_font.hpp"

namespace pivot::sim {

namespace {

void set_pixel(RgbImage& img, int x, int y, const Rgb& rgb) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
  std::uint8_t* px = &img.pixels[3 * (static_cast<std::size_t>(y) * img.width + x)];
  px[0] = rgb[0], px[1] = rgb[1], px[2] = rgb[2];
}

const Rgb kBlack{0, 0, 0}, kGrid{220, 220, 220}, kText{40, 40, 40};

// A tick step of 1, 2 or 5 × 10^k giving at most `max_ticks` intervals over `span`.
double nice_step(double span, int max_ticks) {
  if (!(span > 0)) return 1;
  const double raw = span / max_ticks;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

std::string tick_label(double v, bool percent) {
  char buf[32];
  if (percent)
    std::snprintf(buf, sizeof buf, "%g%%", std::round(v * 1000) / 10);
  else
    std::snprintf(buf, sizeof buf, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

// The plotting rectangle of a chart and the maps from data to pixels.
struct Frame {
  int left, top, right, bottom;
  double x_min, x_max, y_min, y_max;
  [[nodiscard]] double px(double x) const {
    return left + (x - x_min) / (x_max - x_min) * (right - left);
  }
  [[nodiscard]] double py(double y) const {
    return bottom - (y - y_min) / (y_max - y_min) * (bottom - top);
  }
};

// Grid, axes and tick labels of a frame.
void draw_axes(RgbImage& img, const Frame& f, double x_step, double y_step, bool x_percent,
               bool y_ticks) {
  for (double x = f.x_min; x <= f.x_max + 1e-9 * x_step; x += x_step) {
    draw_line(img, f.px(x), f.top, f.px(x), f.bottom, kGrid);
    const std::string s = tick_label(x, x_percent);
    draw_text(img, static_cast<int>(f.px(x)) - text_width(s) / 2, f.bottom + 6, s, kText);
  }
  if (y_ticks) {
    for (double y = f.y_min; y <= f.y_max + 1e-9 * y_step; y += y_step) {
      draw_line(img, f.left, f.py(y), f.right, f.py(y), kGrid);
      const std::string s = tick_label(y, false);
      draw_text(img, f.left - 6 - text_width(s), static_cast<int>(f.py(y)) - 3, s, kText);
    }
  }
  draw_line(img, f.left, f.bottom, f.right, f.bottom, kBlack, 2);
  draw_line(img, f.left, f.top, f.left, f.bottom, kBlack, 2);
}

void draw_centred(RgbImage& img, int cx, int y, const std::string& s, int scale = 1) {
  draw_text(img, cx - text_width(s, scale) / 2, y, s, kText, scale);
}

}  // namespace

RgbImage blank_image(int width, int height) {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("blank_image: size " + std::to_string(width) + " x " +
                                std::to_string(height) + " is not positive");
  RgbImage img;
  img.width = width;
  img.height = height;
  img.pixels.assign(3 * static_cast<std::size_t>(width) * height, 255);
  return img;
}

void draw_line(RgbImage& img, double x0, double y0, double x1, double y1, const Rgb& rgb,
               int thickness) {
  const int steps =
      static_cast<int>(std::ceil(std::max(std::fabs(x1 - x0), std::fabs(y1 - y0)))) + 1;
  for (int i = 0; i <= steps; ++i) {
    const double t = static_cast<double>(i) / steps;
    const int x = static_cast<int>(std::lround(x0 + t * (x1 - x0)));
    const int y = static_cast<int>(std::lround(y0 + t * (y1 - y0)));
    for (int dy = -thickness / 2; dy <= thickness / 2; ++dy)
      for (int dx = -thickness / 2; dx <= thickness / 2; ++dx) set_pixel(img, x + dx, y + dy, rgb);
  }
}

void fill_rect(RgbImage& img, int x0, int y0, int x1, int y1, const Rgb& rgb) {
  for (int y = std::max(0, y0); y <= std::min(img.height - 1, y1); ++y)
    for (int x = std::max(0, x0); x <= std::min(img.width - 1, x1); ++x) set_pixel(img, x, y, rgb);
}

void draw_circle(RgbImage& img, double cx, double cy, double r, const Rgb& rgb, int thickness) {
  const double inner = std::max(0.0, r - thickness);
  const int x0 = static_cast<int>(std::floor(cx - r)), x1 = static_cast<int>(std::ceil(cx + r));
  const int y0 = static_cast<int>(std::floor(cy - r)), y1 = static_cast<int>(std::ceil(cy + r));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const double d = std::hypot(x - cx, y - cy);
      if (d <= r && d >= inner) set_pixel(img, x, y, rgb);
    }
  }
}

bool has_glyph(char c) { return internal::glyph_present(c); }

int text_width(std::string_view text, int scale) {
  return text.empty() ? 0 : (static_cast<int>(text.size()) * kGlyphAdvance - 1) * scale;
}

int draw_text(RgbImage& img, int x, int y, std::string_view text, const Rgb& rgb, int scale) {
  int pen = x;
  for (char c : text) {
    const auto& rows = internal::glyph_rows(c);
    for (int r = 0; r < kGlyphHeight; ++r)
      for (int col = 0; col < kGlyphWidth; ++col)
        if (rows[r] & (1u << (kGlyphWidth - 1 - col)))
          fill_rect(img, pen + col * scale, y + r * scale, pen + (col + 1) * scale - 1,
                    y + (r + 1) * scale - 1, rgb);
    pen += kGlyphAdvance * scale;
  }
  return text_width(text, scale);
}

Rgb series_colour(int index) {
  static constexpr Rgb kColours[] = {
      {31, 119, 180}, {255, 127, 14},  {44, 160, 44},   {214, 39, 40},  {148, 103, 189},
      {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  return kColours[static_cast<std::size_t>(index) % std::size(kColours)];
}

logs::Status plot_scatter(const ScatterChart& chart, const std::string& path, int width,
                          int height) {
  if (width < 200 || height < 150)
    return logs::Status::error(path + ": a scatter chart needs at least 200 x 150 pixels");
  if (chart.points.empty()) return logs::Status::error(path + ": scatter chart has no points");
  double y_top = 0;
  for (const ScatterPoint& p : chart.points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.share) || p.share < 0)
      return logs::Status::error(path + ": point \"" + p.label + "\" is not finite");
    y_top = std::max(y_top, p.y);
  }
  Frame f{80, 40, width - 30, height - 55, chart.x_min, chart.x_max, chart.y_min, chart.y_max};
  if (!(f.x_max > f.x_min)) return logs::Status::error(path + ": empty x range");
  double y_step;
  if (f.y_max <= f.y_min) {
    f.y_min = 0;
    y_step = nice_step(y_top > 0 ? 1.15 * y_top : 1.0, 8);
    f.y_max = y_step * std::max(1.0, std::ceil(1.15 * y_top / y_step));
  } else {
    y_step = nice_step(f.y_max - f.y_min, 8);
  }
  RgbImage img = blank_image(width, height);
  draw_axes(img, f, nice_step(f.x_max - f.x_min, 10), y_step, chart.x_percent, true);
  draw_centred(img, width / 2, 10, chart.title, 2);
  draw_centred(img, (f.left + f.right) / 2, height - 22, chart.x_label);
  draw_text(img, 8, f.top - 14, chart.y_label, kText);
  struct Box {
    int x0, y0, x1, y1;
  };
  std::vector<Box> labels;
  const auto overlaps = [&](const Box& b) {
    for (const Box& o : labels)
      if (b.x0 <= o.x1 && o.x0 <= b.x1 && b.y0 <= o.y1 && o.y0 <= b.y1) return true;
    return false;
  };
  for (std::size_t i = 0; i < chart.points.size(); ++i) {
    const ScatterPoint& p = chart.points[i];
    const Rgb c = series_colour(static_cast<int>(i));
    const double r = std::max(3.0, chart.full_radius * std::sqrt(p.share));
    const double cx = f.px(p.x), cy = f.py(p.y);
    draw_circle(img, cx, cy, r, c, 2);
    draw_circle(img, cx, cy, 2, c, 2);
    // The label right of the ring, shifted 10 pixels at a time (down, up, ...) off earlier ones.
    const int x = static_cast<int>(cx + r) + 4, w = text_width(p.label);
    Box b{x, static_cast<int>(cy) - 3, x + w, static_cast<int>(cy) + kGlyphHeight - 3};
    for (int k = 1; k < 40 && overlaps(b); ++k) {
      const int dy = (k % 2 ? 1 : -1) * 10 * ((k + 1) / 2);
      b.y0 = static_cast<int>(cy) - 3 + dy;
      b.y1 = b.y0 + kGlyphHeight;
    }
    labels.push_back(b);
    draw_text(img, b.x0, b.y0, p.label, c);
  }
  return write_png(path, img);
}

logs::Status plot_histograms(const HistogramChart& chart, const std::string& path, int width,
                             int panel_height) {
  if (width < 400 || panel_height < 50)
    return logs::Status::error(path + ": histograms need a width of 400 and panels of 50 pixels");
  if (chart.series.empty()) return logs::Status::error(path + ": histogram chart has no series");
  const std::size_t bins = chart.series[0].fractions.size();
  if (bins == 0) return logs::Status::error(path + ": histograms have no bins");
  for (const HistogramSeries& s : chart.series) {
    if (s.fractions.size() != bins)
      return logs::Status::error(path + ": series \"" + s.label + "\" has " +
                                 std::to_string(s.fractions.size()) + " bins, not " +
                                 std::to_string(bins));
    for (double v : s.fractions)
      if (!std::isfinite(v) || v < 0)
        return logs::Status::error(path + ": series \"" + s.label + "\" has a bad fraction");
  }
  const int top = 40, bottom_margin = 50, left = 250, right = width - 20;
  const int height = top + panel_height * static_cast<int>(chart.series.size()) + bottom_margin;
  RgbImage img = blank_image(width, height);
  draw_centred(img, width / 2, 10, chart.title, 2);
  const double x_max = chart.bin_width * static_cast<double>(bins);
  const double x_step = nice_step(x_max, 10);
  const double bar = static_cast<double>(right - left) / static_cast<double>(bins);
  for (std::size_t k = 0; k < chart.series.size(); ++k) {
    const HistogramSeries& s = chart.series[k];
    const int y0 = top + panel_height * static_cast<int>(k), y1 = y0 + panel_height - 8;
    const double peak = *std::max_element(s.fractions.begin(), s.fractions.end());
    const Rgb c = series_colour(static_cast<int>(k));
    for (double x = 0; x <= x_max + 1e-9 * x_step; x += x_step) {
      const double px = left + x / x_max * (right - left);
      draw_line(img, px, y0, px, y1, kGrid);
    }
    for (std::size_t b = 0; b < bins; ++b) {
      if (!(peak > 0) || s.fractions[b] <= 0) continue;
      const int h = static_cast<int>(std::lround(s.fractions[b] / peak * (y1 - y0 - 4)));
      fill_rect(img, static_cast<int>(left + b * bar) + 1, y1 - h,
                static_cast<int>(left + (b + 1) * bar) - 1, y1, c);
    }
    draw_line(img, left, y1, right, y1, kBlack, 1);
    draw_text(img, 8, y0 + 8, s.label, c);
    char line[96];
    std::snprintf(line, sizeof line, "n %ld, mean %.1f", s.count, s.mean);
    draw_text(img, 8, y0 + 20, line, kText);
    std::snprintf(line, sizeof line, "peak bin %.1f%%", 100 * peak);
    draw_text(img, 8, y0 + 32, line, kText);
  }
  const int axis_y = top + panel_height * static_cast<int>(chart.series.size()) - 8;
  for (double x = 0; x <= x_max + 1e-9 * x_step; x += x_step) {
    const double px = left + x / x_max * (right - left);
    const std::string s = tick_label(x, false);
    draw_text(img, static_cast<int>(px) - text_width(s) / 2, axis_y + 6, s, kText);
  }
  draw_centred(img, (left + right) / 2, height - 20, chart.x_label);
  return write_png(path, img);
}

}  // namespace pivot::sim
