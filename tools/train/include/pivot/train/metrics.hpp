// Binary classification metrics of the precondition model, its PR and ROC curves, and PNG plots of
// them (drawn into an RGB buffer, written with the repo's PNG writer).
#pragma once

#include <array>
#include <span>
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

// The dynamics head's error as an ADD: the mean distance, over the object's points placed at the
// subgoal (x, y, z interleaved, relative to the subgoal's origin, metres), between where a planar
// delta (dx, dy metres, dyaw radians about world z through the origin, as a sample's reached_delta)
// puts each point and where another puts it. With `predicted` all zeros it is the ADD of using the
// subgoal itself as the prediction. Errors: no points, a size not a multiple of 3.
[[nodiscard]] logs::Status planar_delta_add(std::span<const float> points_at_subgoal,
                                            const std::array<float, 3>& reached,
                                            const std::array<float, 3>& predicted, double* add);

// A sample's object points (world frame) as they lie at its subgoal, relative to the subgoal's
// origin: moved to their centroid and turned by the encoding's rotation q[3..8] (the first two
// columns of R_WOgoal · R_WOᵀ). The centroid stands in for the object's origin (for a cuboid's
// visible faces it is a few centimetres off the centre), for the subgoal and a prediction alike.
[[nodiscard]] std::vector<float> points_at_subgoal(std::span<const float> object_xyz,
                                                   const std::array<float, 12>& q);

}  // namespace pivot::train
