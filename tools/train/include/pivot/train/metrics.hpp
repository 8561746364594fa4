// Binary classification metrics of the precondition model, its PR and ROC curves, and PNG plots of
// them (drawn into an RGB buffer, written with the repo's PNG writer).
#pragma once

#include <string>
#include <vector>

#include "pivot/logs/status.hpp"

namespace pivot::train {

// Counts and rates at one threshold. precision is 1 with no predicted positives (nothing claimed),
// recall is 1 with no actual positives; loss is the mean binary cross-entropy of the probabilities
// (clamped to [1e-7, 1 − 1e-7]) unless a caller sets it from logits.
struct BinaryMetrics {
  long n = 0, tp = 0, fp = 0, tn = 0, fn = 0;
  double accuracy = 0, precision = 0, recall = 0, loss = 0;
};

// Metrics of probabilities against 0/1 labels (same length, else std::invalid_argument); a sample
// is predicted positive when its probability is >= threshold.
[[nodiscard]] BinaryMetrics compute_metrics(const std::vector<float>& probabilities,
                                            const std::vector<int>& labels, double threshold = 0.5);

// One point of a curve per distinct probability (as threshold), from the highest down.
struct CurvePoint {
  double threshold = 0;
  double x = 0, y = 0;  // PR: (recall, precision); ROC: (false positive rate, true positive rate)
};
[[nodiscard]] std::vector<CurvePoint> pr_curve(const std::vector<float>& probabilities,
                                               const std::vector<int>& labels);
[[nodiscard]] std::vector<CurvePoint> roc_curve(const std::vector<float>& probabilities,
                                                const std::vector<int>& labels);
// Area under a curve (trapezoids over x; ROC starts at (0, 0)).
[[nodiscard]] double area_under(const std::vector<CurvePoint>& curve);

// Draws the curve on axes [0, 1] × [0, 1] (size × size pixels, gridlines every 0.1) and writes the
// PNG at `path`. Errors are the PNG writer's (naming the path).
[[nodiscard]] logs::Status plot_curve(const std::vector<CurvePoint>& curve, const std::string& path,
                                      int size = 512);

}  // namespace pivot::train
