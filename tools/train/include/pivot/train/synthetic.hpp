// A small generated dataset with a learnable rule, until the simulator's data generation fills
// real shards (docs/training.md "Generated dataset"). Deterministic from the seed.
//
// Each scene: a box (base size 0.10 × 0.08 × 0.14 m, scaled per axis by a factor uniform in
// [0.6, 1.3]) standing on a shelf floor (z = 0) in front of a back wall (the plane y = 0.30 m),
// its back face 0.5–12 cm from the wall; noisy points on the box's five visible faces (object) and
// on the floor and wall (environment), world frame. Each parameter: a planar push of 2–12 cm in a
// random direction u with a small yaw (±0.3 rad), and a contact point on one of the box's five
// visible faces (half the time the side face most opposite u).
//
// The rule: label 1 iff (a) the contact face's outward normal n has n·u <= -0.5 (the robot pushes
// into the face from behind, within 60 degrees) and (b) the pushed box does not enter the wall
// (its back face's y plus the push's y component stays <= 0.30 m). Parameters within a margin of
// either boundary (|n·u + 0.5| < 0.1, or within 1 cm of the wall) are redrawn, so the rule has a
// margin; then each label is flipped with probability `label_noise`, so the best any classifier
// can do on this data is an accuracy of 1 − label_noise.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pivot/logs/status.hpp"
#include "pivot/train/dataset.hpp"

namespace pivot::train {

struct SyntheticOptions {
  std::uint64_t seed = 1;
  int scenes = 200;
  int params_per_scene = 10;
  int object_points = 400;  // points drawn on the box (>= 256 so the trainer subsamples)
  int env_points = 600;
  float label_noise = 0.05f;  // probability that a label is flipped, in [0, 0.5)
};

// The rule's label before noise (exposed for tests): `q` the parameter encoding (its translation
// q[0..2] is the push), `contact_face` 0..3 = the +x, −x, +y, −y side faces, 4 = the top,
// `wall_gap` metres from the box's back face to the wall.
[[nodiscard]] int synthetic_rule(const std::array<float, 12>& q, int contact_face, float wall_gap);

// All samples of the dataset, scene after scene (params_per_scene samples each).
// Throws std::invalid_argument naming a bad option (counts < 1, noise outside [0, 0.5)).
[[nodiscard]] std::vector<Sample> make_synthetic_samples(const SyntheticOptions& options);

// Writes the dataset as `shards` MCAP shards `dir`/shard-000.mcap … (scenes split evenly; the
// directory is created). `paths` receives the shard paths written.
[[nodiscard]] Status write_synthetic_dataset(const std::string& dir,
                                             const SyntheticOptions& options, int shards,
                                             std::vector<std::string>& paths);

}  // namespace pivot::train
