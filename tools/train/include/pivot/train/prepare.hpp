// Turning a dataset sample into the network's input (docs/inference.md "Inputs"): subsample 256
// object and 256 environment points, centre them on the object points' centroid (scene frame), and
// compute the sampled and grouped indices with the engine's own FPS and ball query, so the trainer
// and the engine see identical groups.
#pragma once

#include <array>
#include <random>
#include <vector>

#include "pivot/inference/weights.hpp"
#include "pivot/train/dataset.hpp"

namespace pivot::train {

// One sample ready for the network. Copyable; reused across calls without reallocating.
struct NetInput {
  std::vector<float> xyz;     // (n_object_points + n_env_points) × 3, object first, scene frame
  std::array<float, 12> q{};  // parameter encoding (unchanged from the sample)
  std::vector<int> sa1_centroids;  // sa1.centroids indices into xyz
  std::vector<int> sa1_groups;     // sa1.centroids × sa1.neighbours indices into xyz
  std::vector<int> sa2_centroids;  // sa2.centroids indices into the SA1 centroids
  std::vector<int> sa2_groups;     // sa2.centroids × sa2.neighbours indices into the SA1 centroids
  std::vector<float> sa1_xyz;      // sa1.centroids × 3 (scratch: the SA1 centroids' positions)
  int label = 0;
  bool has_reached_delta = false;
  std::array<float, 3> reached_delta{};
};

// Picks the config's point counts from the sample: with at least that many points, a random subset
// in random order (without replacement); with fewer, all of them in random order followed by random
// repeats. Then centres on the chosen object points' centroid and groups (group_points).
// Preconditions (asserted): check_sample(sample) passed and config passed validate_weights' config
// checks.
void prepare_input(const Sample& sample, const inference::ModelConfig& config, std::mt19937_64& rng,
                   NetInput& out);

// Fills the four index arrays of `in` from in.xyz with farthest_point_sample and ball_query.
void group_points(const inference::ModelConfig& config, NetInput& in);

}  // namespace pivot::train
