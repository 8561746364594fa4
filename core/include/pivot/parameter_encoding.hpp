// The precondition model's parameter encoding q (docs/inference.md): what the trainer stores in
// a sample's `param` and what the planner passes to the scorer, computed the same way for both.
//
// Frames and units: world W; the perceived object frame O (ObjectPrimitive::X_WO); metres.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <span>

#include "pivot/perception.hpp"
#include "pivot/skill_parameters.hpp"

namespace pivot {

// The 12 floats of q for `parameter` on `object` (its pose the current estimate):
//   q[0..2]  p_WOgoal − p_WO, metres;
//   q[3..8]  the first two columns of R_WOgoal · R_WOᵀ, column-major;
//   q[9..11] the robot contact point X_WO · p_OC, world axes, relative to p_W_centroid, the
//            centroid of the object points that go with the sample (centroid_of_points).
[[nodiscard]] std::array<float, 12> encode_parameter(const ObjectPrimitive& object,
                                                     const HfvcParameter& parameter,
                                                     const Eigen::Vector3d& p_W_centroid);

// The mean of points given as x, y, z interleaved floats (summed in double, as the trainer
// centres its scenes). Zero for no points. The size must be a multiple of 3 (asserted).
[[nodiscard]] Eigen::Vector3d centroid_of_points(std::span<const float> xyz);

}  // namespace pivot
