#include "pivot/train/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "pivot/sim/png.hpp"

namespace pivot::train {

namespace {

void check_lengths(const std::vector<float>& p, const std::vector<int>& labels) {
  if (p.size() != labels.size()) {
    throw std::invalid_argument("metrics: " + std::to_string(p.size()) + " probabilities but " +
                                std::to_string(labels.size()) + " labels");
  }
}

// Cumulative true and false positives at each distinct probability, from the highest down.
struct Sweep {
  std::vector<double> threshold;
  std::vector<long> tp, fp;
  long positives = 0, negatives = 0;
};

Sweep sweep(const std::vector<float>& p, const std::vector<int>& labels) {
  check_lengths(p, labels);
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p[a] > p[b]; });
  Sweep s;
  long tp = 0, fp = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    (labels[order[i]] ? tp : fp) += 1;
    if (i + 1 == order.size() || p[order[i + 1]] != p[order[i]]) {
      s.threshold.push_back(p[order[i]]);
      s.tp.push_back(tp);
      s.fp.push_back(fp);
    }
  }
  s.positives = tp;
  s.negatives = fp;
  return s;
}

void set_pixel(sim::RgbImage& img, int x, int y, const std::uint8_t rgb[3]) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
  std::uint8_t* px = &img.pixels[3 * (static_cast<std::size_t>(y) * img.width + x)];
  px[0] = rgb[0], px[1] = rgb[1], px[2] = rgb[2];
}

// A line of the given thickness between two pixel positions (sampled densely).
void draw_line(sim::RgbImage& img, double x0, double y0, double x1, double y1,
               const std::uint8_t rgb[3], int thickness) {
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

}  // namespace

BinaryMetrics compute_metrics(const std::vector<float>& p, const std::vector<int>& labels,
                              double threshold) {
  check_lengths(p, labels);
  BinaryMetrics m;
  double loss = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const bool predicted = p[i] >= threshold;
    const bool actual = labels[i] != 0;
    m.tp += predicted && actual;
    m.fp += predicted && !actual;
    m.tn += !predicted && !actual;
    m.fn += !predicted && actual;
    const double q = std::clamp(static_cast<double>(p[i]), 1e-7, 1.0 - 1e-7);
    loss -= actual ? std::log(q) : std::log(1.0 - q);
  }
  m.n = static_cast<long>(p.size());
  m.accuracy = m.n ? static_cast<double>(m.tp + m.tn) / m.n : 0.0;
  m.precision = m.tp + m.fp ? static_cast<double>(m.tp) / (m.tp + m.fp) : 1.0;
  m.recall = m.tp + m.fn ? static_cast<double>(m.tp) / (m.tp + m.fn) : 1.0;
  m.loss = m.n ? loss / m.n : 0.0;
  return m;
}

std::vector<CurvePoint> pr_curve(const std::vector<float>& p, const std::vector<int>& labels) {
  const Sweep s = sweep(p, labels);
  std::vector<CurvePoint> out;
  for (std::size_t i = 0; i < s.threshold.size(); ++i) {
    const double recall = s.positives ? static_cast<double>(s.tp[i]) / s.positives : 1.0;
    const double precision = static_cast<double>(s.tp[i]) / (s.tp[i] + s.fp[i]);
    out.push_back({s.threshold[i], recall, precision});
  }
  return out;
}

std::vector<CurvePoint> roc_curve(const std::vector<float>& p, const std::vector<int>& labels) {
  const Sweep s = sweep(p, labels);
  std::vector<CurvePoint> out{{1.0 + 1e-9, 0.0, 0.0}};
  for (std::size_t i = 0; i < s.threshold.size(); ++i) {
    const double fpr = s.negatives ? static_cast<double>(s.fp[i]) / s.negatives : 0.0;
    const double tpr = s.positives ? static_cast<double>(s.tp[i]) / s.positives : 1.0;
    out.push_back({s.threshold[i], fpr, tpr});
  }
  return out;
}

double area_under(const std::vector<CurvePoint>& c) {
  double a = 0;
  for (std::size_t i = 1; i < c.size(); ++i)
    a += (c[i].x - c[i - 1].x) * 0.5 * (c[i].y + c[i - 1].y);
  return a;
}

logs::Status plot_curve(const std::vector<CurvePoint>& curve, const std::string& path, int size) {
  sim::RgbImage img;
  img.width = img.height = size;
  img.pixels.assign(3 * static_cast<std::size_t>(size) * size, 255);
  const int margin = size / 16;
  const double span = size - 2 * margin;
  auto px = [&](double x) { return margin + x * span; };
  auto py = [&](double y) { return size - 1 - margin - y * span; };
  const std::uint8_t grid[3] = {220, 220, 220}, axis[3] = {0, 0, 0}, line[3] = {20, 90, 200};
  for (int i = 0; i <= 10; ++i) {
    const double t = i / 10.0;
    draw_line(img, px(t), py(0), px(t), py(1), grid, 1);
    draw_line(img, px(0), py(t), px(1), py(t), grid, 1);
  }
  draw_line(img, px(0), py(0), px(1), py(0), axis, 2);
  draw_line(img, px(0), py(0), px(0), py(1), axis, 2);
  for (std::size_t i = 1; i < curve.size(); ++i) {
    draw_line(img, px(curve[i - 1].x), py(curve[i - 1].y), px(curve[i].x), py(curve[i].y), line, 3);
  }
  return sim::write_png(path, img);
}

}  // namespace pivot::train
