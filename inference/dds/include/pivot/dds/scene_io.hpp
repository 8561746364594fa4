// Scenes for `pivot-dds score`, the server tests and the benchmark: read from a JSON file, or made
// at random (seeded, deterministic) for a model config. Plain data.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pivot/inference/weights.hpp"
#include "pivot/logs/status.hpp"

namespace pivot::dds {

/// One scene in the scene frame (metres) and N parameter vectors. Copyable.
struct SceneQuery {
  std::vector<float> object_xyz;  ///< n_object × 3
  std::vector<float> env_xyz;     ///< n_env × 3
  std::vector<float> params;      ///< N × param_dim
};

/// A random scene for `config`: object points in a 6 cm box around the origin, environment points
/// on a shelf board and back wall near it, and n_params parameter vectors (translations within
/// ±5 cm, a rotation about z within ±0.5 rad, a contact point on the box). Deterministic per seed.
[[nodiscard]] SceneQuery random_scene(const inference::ModelConfig& config, int n_params,
                                      std::uint64_t seed);

/// Reads {"object_xyz": [[x,y,z],…], "env_xyz": [[x,y,z],…], "params": [[…],…]} (params
/// optional). Errors name the path and the field ("scene.json: object_xyz[3] has 2 values, want
/// 3").
[[nodiscard]] logs::Status load_scene_json(const std::string& path, SceneQuery* out);

}  // namespace pivot::dds
