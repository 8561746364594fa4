// What data generation and the task loop both take from a capture for the precondition model:
// seeded streams, the truth's segmentation of the fused cloud, and seeded point subsets. One copy,
// so that the loop's states are prepared exactly as the training samples were.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "pivot/sim/point_cloud.hpp"

namespace pivot::sim::internal {

// A seed for a stream of its own per (scene, use, index) (splitmix64 of the combination).
[[nodiscard]] std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t use, std::uint64_t index);

// The fused cloud's points the simulator labelled object, and shelf (floor and walls).
void truth_indices(const PointCloud& fused, std::vector<int>& object, std::vector<int>& env);

// The points of `indices` into `points`, or a seeded uniform subset of `keep` of them (in index
// order) when there are more; x, y, z interleaved.
void keep_points(const std::vector<Eigen::Vector3f>& points, std::vector<int> indices, int keep,
                 std::uint64_t seed, std::vector<float>& out);

}  // namespace pivot::sim::internal
