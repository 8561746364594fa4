// What data generation and the task loop both take from a capture for the precondition model:
// seeded streams, the truth's segmentation of the fused cloud, and seeded point subsets. One copy,
// so that the loop's states are prepared exactly as the training samples were.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "pivot/perception.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/point_cloud.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::sim::internal {

// A seed for a stream of its own per (scene, use, index) (splitmix64 of the combination).
[[nodiscard]] std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t use, std::uint64_t index);

// The fused cloud's points the simulator labelled object, and shelf (floor and walls).
void truth_indices(const PointCloud& fused, std::vector<int>& object, std::vector<int>& env);

// The points of `indices` into `points`, or a seeded uniform subset of `keep` of them (in index
// order) when there are more; x, y, z interleaved.
void keep_points(const std::vector<Eigen::Vector3f>& points, std::vector<int> indices, int keep,
                 std::uint64_t seed, std::vector<float>& out);

// What the model and the skills know of a capture: the object's primitive and the environment's
// planes (perceived, or with `truth` the scene's own), and the kept points (object_points and
// env_points of them, seeded streams 1 and 2 of `seed`; x, y, z interleaved, world frame).
struct ModelObservation {
  ObjectPrimitive object;
  std::vector<EnvironmentPlane> planes;
  std::vector<float> object_xyz, env_xyz;
  // What perception made of the whole fused cloud (segmentation, both fits, contact candidates),
  // for the logs; empty with `truth`.
  bool perceived = false;
  PerceptionResult perception;
};
// Empty when it worked; else why not ("perception: ...", "no object or no environment points").
// one_object: the scene is known to hold one object, so every object cluster is a piece of it (a
// toppled object split by its own shadow), fitted together (PerceptionOptions::
// merge_object_clusters); otherwise more than one cluster is an error.
[[nodiscard]] std::string observe_for_model(const Scene& scene, const SceneCapture& capture,
                                            bool truth, int object_points, int env_points,
                                            std::uint64_t seed, ModelObservation& out,
                                            bool one_object = false);

}  // namespace pivot::sim::internal
