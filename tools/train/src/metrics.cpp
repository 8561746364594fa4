#include "pivot/train/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "pivot/sim/plot.hpp"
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
  if (size <= 0) return logs::Status::error(path + ": plot size " + std::to_string(size));
  sim::RgbImage img = sim::blank_image(size, size);
  const int margin = size / 16;
  const double span = size - 2 * margin;
  auto px = [&](double x) { return margin + x * span; };
  auto py = [&](double y) { return size - 1 - margin - y * span; };
  const sim::Rgb grid{220, 220, 220}, axis{0, 0, 0}, line{20, 90, 200};
  for (int i = 0; i <= 10; ++i) {
    const double t = i / 10.0;
    sim::draw_line(img, px(t), py(0), px(t), py(1), grid, 1);
    sim::draw_line(img, px(0), py(t), px(1), py(t), grid, 1);
  }
  sim::draw_line(img, px(0), py(0), px(1), py(0), axis, 2);
  sim::draw_line(img, px(0), py(0), px(0), py(1), axis, 2);
  for (std::size_t i = 1; i < curve.size(); ++i) {
    sim::draw_line(img, px(curve[i - 1].x), py(curve[i - 1].y), px(curve[i].x), py(curve[i].y),
                   line, 3);
  }
  return sim::write_png(path, img);
}

logs::Status planar_delta_add(std::span<const float> points, const std::array<float, 3>& reached,
                              const std::array<float, 3>& predicted, double* add) {
  if (points.empty() || points.size() % 3 != 0)
    return logs::Status::error("planar_delta_add: " + std::to_string(points.size()) +
                               " floats of points (a positive multiple of 3 is needed)");
  const double ca = std::cos(reached[2]), sa = std::sin(reached[2]);
  const double cb = std::cos(predicted[2]), sb = std::sin(predicted[2]);
  double sum = 0;
  const std::size_t n = points.size() / 3;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = points[3 * i], y = points[3 * i + 1];
    // Each delta turns the point about the origin, then shifts it; z is not moved by either.
    const double ex = (ca * x - sa * y + reached[0]) - (cb * x - sb * y + predicted[0]);
    const double ey = (sa * x + ca * y + reached[1]) - (sb * x + cb * y + predicted[1]);
    sum += std::hypot(ex, ey);
  }
  *add = sum / static_cast<double>(n);
  return logs::Status::ok();
}

std::vector<float> points_at_subgoal(std::span<const float> xyz, const std::array<float, 12>& q) {
  const std::size_t n = xyz.size() / 3;
  double c[3] = {0, 0, 0};
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) c[k] += xyz[3 * i + k];
  for (double& v : c) v /= std::max<std::size_t>(n, 1);
  // R's columns: q[3..5], q[6..8], and their cross product.
  const double a[3] = {q[3], q[4], q[5]}, b[3] = {q[6], q[7], q[8]};
  const double e[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                       a[0] * b[1] - a[1] * b[0]};
  std::vector<float> out(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const double r[3] = {xyz[3 * i] - c[0], xyz[3 * i + 1] - c[1], xyz[3 * i + 2] - c[2]};
    for (int k = 0; k < 3; ++k)
      out[3 * i + k] = static_cast<float>(a[k] * r[0] + b[k] * r[1] + e[k] * r[2]);
  }
  return out;
}

}  // namespace pivot::train
